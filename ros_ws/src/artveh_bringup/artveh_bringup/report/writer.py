"""The report being written: its document, verdicts, figures and derived numbers, and the
blocks every paper's section shares (header, failed runs, figures that may fail to draw)."""
from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from matplotlib.figure import Figure

from .document import Doc
from .figures import save_png
from .papers import PAPERS
from .records import RunRecord
from .verdicts import Verdict

__all__ = ["ReportWriter"]


class ReportWriter:
    """Collects the report of ``records`` into ``out`` (figures under ``out/figures``).

    Attributes:
        doc: The document.
        verdicts: Every verdict, in document order.
        figures: Every PNG written.
        extra: Derived numbers for metrics.json (``derived``), by section.
    """

    def __init__(self, records: Mapping[str, RunRecord], out: Path) -> None:
        self.records = dict(records)
        self.out = out
        self.figdir = out / "figures"
        self.doc = Doc()
        self.verdicts: list[Verdict] = []
        self.figures: list[Path] = []
        self.extra: dict[str, Any] = {}
        #: Stamped on every verdict added without a fidelity (the section's runs' fidelity).
        self.fidelity: str | None = None

    def figure(self, fig: Figure, name: str, caption: str) -> None:
        """Save ``fig`` as ``figures/<name>.png`` and put it in the document with its caption."""
        p = save_png(fig, self.figdir / f"{name}.png")
        self.figures.append(p)
        self.doc.fig(f"figures/{p.name}", caption)

    def safe_figure(self, make: Callable[[], Figure], name: str, caption: str) -> None:
        """:meth:`figure` of ``make()``; a figure that fails to draw is named in the document instead."""
        try:
            fig = make()
        except Exception as exc:  # noqa: BLE001 - one bad figure must not lose the report
            self.doc.p(f"Figure '{name}' could not be drawn: {type(exc).__name__}: {exc}", "failed")
            return
        self.figure(fig, name, caption)

    def safe_block(self, make: Callable[[], None], what: str) -> None:
        """Run ``make`` (it writes into the document); a failure is named in the document instead."""
        try:
            make()
        except Exception as exc:  # noqa: BLE001 - one bad block must not lose the report
            self.doc.p(f"The {what} could not be written: {type(exc).__name__}: {exc}", "failed")

    def add_verdicts(self, vs: Iterable[Verdict]) -> None:
        """Keep the verdicts and put them in the document."""
        for v in vs:
            if v.fidelity is None:
                v.fidelity = self.fidelity
            self.verdicts.append(v)
            self.doc.verdict(v)

    def failed_list(self, recs: Sequence[RunRecord]) -> None:
        """The runs of ``recs`` that failed, with why."""
        bad = [r for r in recs if r.failed]
        if bad:
            self.doc.p("Runs that failed (left out of the figures; their verdicts are 'not judged'):", "failed")
            self.doc.ul([f"{r.name}: {r.failure_text()}" for r in bad])

    def paper_header(self, key: str, recs: Sequence[RunRecord]) -> None:
        """A paper's title, experiment, claims and our runs."""
        info = PAPERS[key]
        self.doc.h(2, info.title, f"paper-{key.lower()}")
        self.doc.h(3, "The experiment")
        self.doc.p(info.experiment)
        self.doc.p(f"What the thesis concludes: {info.claims}")
        if recs:
            self.doc.h(3, "Our runs")
            items = []
            for r in recs:
                desc = ""
                if r.run is not None and r.run.scenario is not None and r.run.scenario.description:
                    desc = " -- " + " ".join(r.run.scenario.description.split())
                state = f"FAILED ({r.failure_text(160)})" if r.failed else f"{r.outcome}"
                items.append(f"{r.name}: {state}{desc}")
            self.doc.ul(items)
