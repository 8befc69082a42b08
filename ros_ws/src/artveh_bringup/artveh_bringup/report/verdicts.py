"""A verdict on one claim of the thesis, and the tally of verdicts.

A verdict is ``True`` (we agree with the thesis), ``False`` (we do not; the sentence says
where), or ``None`` (could not be judged: a run is missing or failed). Verdicts are never
written by hand: each is computed from the measured numbers by a criterion of
:mod:`.criteria`, and its sentence quotes the numbers.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from .formatting import jsonable

__all__ = ["Verdict", "strictly_increasing", "tally"]


@dataclass
class Verdict:
    """Whether our run agrees with one claim of the thesis.

    Attributes:
        paper: ``"A"``..``"D"``.
        experiment: Short id, e.g. ``"fig4-5 S-curve paths"``.
        claim: What the thesis says.
        criterion: The explicit test applied to our numbers.
        agree: True, False, or None (could not be judged).
        sentence: The plain sentence for the report, with the numbers.
        numbers: The numbers it was decided on.
        beyond: A check beyond the thesis (not a verdict on it).
        fidelity: The runs' fidelity (``thesis``, ``extended``; ``any`` when no fidelity switch
            applies, e.g. open loop or the model; None: not stated).
    """

    paper: str
    experiment: str
    claim: str
    criterion: str
    agree: bool | None
    sentence: str
    numbers: dict[str, Any] = field(default_factory=dict)
    beyond: bool = False
    fidelity: str | None = None

    @property
    def label(self) -> str:
        if self.beyond:
            return {True: "beyond thesis: passed", False: "beyond thesis: failed",
                    None: "beyond thesis: not judged"}[self.agree]
        return {True: "agree", False: "disagree", None: "not judged"}[self.agree]

    def to_dict(self) -> dict[str, Any]:
        return {"paper": self.paper, "experiment": self.experiment, "claim": self.claim,
                "criterion": self.criterion, "agree": None if self.beyond else self.agree,
                "passed": self.agree if self.beyond else None, "verdict": self.label,
                "sentence": self.sentence, "numbers": jsonable(self.numbers), "fidelity": self.fidelity}


def tally(verdicts: Sequence[Verdict], fidelity: str | None = None) -> str:
    """'N verdicts: a agree, d disagree, n not judged' (+ the beyond-the-thesis checks).

    Args:
        verdicts: The verdicts.
        fidelity: Count only those of this fidelity (and those where none applies, ``any``);
            None: all.
    """
    if fidelity is not None:
        verdicts = [v for v in verdicts if v.fidelity in (fidelity, "any")]
    th = [v for v in verdicts if not v.beyond]
    bt = [v for v in verdicts if v.beyond]
    text = (f"{len(th)} verdicts on the thesis: {sum(v.agree is True for v in th)} agree, "
            f"{sum(v.agree is False for v in th)} disagree, {sum(v.agree is None for v in th)} not judged")
    if bt:
        text += (f"; {len(bt)} beyond-the-thesis checks: {sum(v.agree is True for v in bt)} passed, "
                 f"{sum(v.agree is False for v in bt)} failed, {sum(v.agree is None for v in bt)} not judged")
    return text


def strictly_increasing(vals: Sequence[float], min_growth: float = 0.0) -> bool:
    """Each value is above the one before it (a positive one by more than the fraction ``min_growth``)."""
    v = [float(x) for x in vals]
    return all(b > a * (1.0 + min_growth) if a > 0 else b > a for a, b in zip(v, v[1:]))
