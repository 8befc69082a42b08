"""Fidelity: the thesis as written, or our extensions, chosen per scenario and per switch.

A scenario's top-level key ``fidelity`` (``thesis`` | ``extended``; default ``extended``, the
behaviour of every run before the key existed) picks the value of every *switch*: a key of a
section (``controller``, ``planner``) whose default ``null`` means "follow the fidelity". A
value written in the file wins over the fidelity, so one feature can be toggled alone.

:data:`SWITCHES` is the one table of them: per switch, the value under ``thesis`` (the thesis
as written; where the text is ambiguous the reading is decided and documented in ``why``) and
under ``extended`` (ours). The scenario resolves them once, when it is validated
(:func:`resolve_section`, called from :class:`~artveh_model.scenario.model.Scenario`), so every
consumer of ``scenario.controller`` / ``scenario.planner`` sees concrete values, never null.
A section built on its own (``ControllerConfig()``) still has nulls; code that takes a bare
section resolves it with :func:`resolve_section` (``extended`` unless told otherwise).

Adding a switch: a field ``key: <type> | None = Field(None, description="...; null: follow
fidelity")`` in the section, and one :class:`Switch` row here (its ``thesis`` value may be a
function of the section, e.g. when it depends on the section's table). ``docs/design.md``
and the report list the table from :func:`switch_rows`.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, TypeVar

from pydantic import BaseModel

__all__ = [
    "DEFAULT_FIDELITY",
    "FIDELITIES",
    "Fidelity",
    "SWITCHES",
    "Switch",
    "resolve_section",
    "switch_rows",
    "switch_value",
]

Fidelity = Literal["thesis", "extended"]
#: The fidelities, in the order the report shows them.
FIDELITIES: tuple[str, ...] = ("thesis", "extended")
#: A scenario without the key: every run as before the key existed.
DEFAULT_FIDELITY: Fidelity = "extended"

M = TypeVar("M", bound=BaseModel)


@dataclass(frozen=True)
class Switch:
    """One feature with a thesis value and an extended value.

    Attributes:
        section: The scenario section holding the key ("controller", "planner").
        key: The key in that section (its default None means "follow the fidelity").
        thesis: The value under ``fidelity: thesis``, or a function of the (unresolved)
            section giving it.
        extended: The value under ``fidelity: extended``, or a function of the section.
        why: One sentence: what the thesis says and what ours does.
    """

    section: str
    key: str
    thesis: Any
    extended: Any
    why: str

    def value(self, section: BaseModel, fidelity: str) -> Any:
        """The switch's value for ``section`` under ``fidelity``."""
        if fidelity not in FIDELITIES:
            raise ValueError(f"fidelity must be one of {FIDELITIES}, got {fidelity!r}")
        v = self.thesis if fidelity == "thesis" else self.extended
        return v(section) if callable(v) else v


def _paper_curvature(section: Any) -> str:
    """paper_b for the Paper B error model, else steady"""
    return "paper_b" if section.effective_model == "paper_b" else "steady"


#: Every switch (module docstring). Order: by section, then as the report lists them.
SWITCHES: tuple[Switch, ...] = (
    Switch("controller", "design_speed_rule", "thesis", "centre",
           "Paper C section 5 builds the 12 controllers at 1, 2 and 3 m/s (and calls the fixed 2nd "
           "'the best under constant speed (1 m/sec)'); ours linearises at the band centres 0.5, 1.5, 2.5 m/s "
           "(artveh_mpc.bank.design_speed)"),
    Switch("controller", "speed_bands", "upper_closed", "table",
           "Table 1 prints 0 <= v < 1, 1 <= v < 2, 2 <= v <= 3, under which the design speeds 1 and 2 m/s "
           "select the band above; the text ties each band to its speed, so thesis reads the bands as "
           "(0, 1], (1, 2], (2, 3] (each controller selected at its design speed); ours: as printed"),
    Switch("controller", "alpha_rule", "coupled_opposite", "coupled",
           "Paper C: 'alpha has the opposite sign of beta'; its only equation, alpha = asin(-lr/(lf+lr) sin gamma), "
           "gives the magnitude; ours: that equation at the straight-course articulation (sign of beta); "
           "artveh_mpc.bank.alpha_nominal"),
    Switch("controller", "curvature_variable", _paper_curvature, "steady",
           "each paper's own third state: Paper B's change of variable (its eq 19) for the Paper B model, "
           "Paper C's ec_hat (eq 19 of Paper C, the steady-turn error) otherwise; ours: Paper C's for both "
           "(artveh_mpc.feedback)"),
    Switch("controller", "slip_compensation", False, True,
           "the thesis feeds the MPC the raw errors; ours forms the course heading error and the slip "
           "steady-turn curvature from the measured slip (artveh_mpc.feedback)"),
    Switch("planner", "small_turn", True, False,
           "Paper D's flowchart (Fig 3 / thesis Fig 2.6): an obstacle within d_min but not within theta_min of "
           "the goal bearing gives a 'small right or left turn' (away from the nearest point, small_turn_angle); "
           "ours steers only on obstacles in front and leaves the rest to the footprint-checked fallbacks"),
    Switch("planner", "smoothing", "bezier", "bspline",
           "eq 9 as written: each window of bezier_points waypoints is one Bezier curve through its first and "
           "last waypoint, windows joined end to end (kinks at the joins); ours: the clamped B-spline whose "
           "pieces are eq 9 curves (curvature-continuous)"),
    Switch("planner", "fallback_fan", False, True,
           "the thesis publishes the Paper D path whatever it meets; ours falls back to a fan of "
           "constant-curvature candidates screened with both bodies' footprints"),
    Switch("planner", "escape_circle", False, True,
           "not in the thesis; ours prefers paths that leave room for a full turn at their end"),
    Switch("planner", "arc_fallback", False, True,
           "the thesis publishes the Bezier path; ours publishes the waypoints' exact arcs when the smoothed "
           "path breaks the curvature limit or the footprint clearance"),
    Switch("planner", "boundary_following", False, True,
           "the thesis has no loop detection; ours switches to Bug1/TangentBug boundary following on a loop "
           "or a stall and declares unreachable on a closed loop"),
    Switch("planner", "escape_search", False, True,
           "not in the thesis; ours (issue 14) searches the sensed map with an articulated hybrid-A* when the "
           "Bug logic is trapped"),
    Switch("planner", "back_up", False, True,
           "the thesis' vehicle only drives forward at constant speed; ours (issue 14) reverses along the trail "
           "it just drove when no plan is clear, then plans again with the wall that trapped it on the map"),
)


def switch_value(section_name: str, key: str, section: BaseModel, fidelity: str) -> Any:
    """The value of one switch for ``section`` under ``fidelity`` (its own value if set)."""
    own = getattr(section, key)
    if own is not None:
        return own
    for sw in SWITCHES:
        if sw.section == section_name and sw.key == key:
            return sw.value(section, fidelity)
    raise KeyError(f"{section_name}.{key} is not a fidelity switch")


def resolve_section(section_name: str, section: M, fidelity: str = DEFAULT_FIDELITY) -> M:
    """``section`` with every null switch set from ``fidelity`` (values given stay).

    Args:
        section_name: "controller", "planner", ...: which rows of :data:`SWITCHES` apply.
        section: The section model (frozen; not modified).
        fidelity: "thesis" or "extended".

    Returns:
        The same object if nothing was null, else a copy with the switches filled in.
    """
    if fidelity not in FIDELITIES:
        raise ValueError(f"fidelity must be one of {FIDELITIES}, got {fidelity!r}")
    updates = {sw.key: sw.value(section, fidelity) for sw in SWITCHES
               if sw.section == section_name and getattr(section, sw.key) is None}
    if not updates:
        return section
    out = section.model_copy(update=updates)
    # The keys the file gave stay the only "set" ones: model_dump(exclude_unset=True) is the file's
    # data again, which Scenario.with_fidelity re-resolves.
    object.__setattr__(out, "__pydantic_fields_set__", set(section.model_fields_set))
    return out


def switch_rows(section_name: str | None = None) -> list[tuple[str, str, str, str]]:
    """``(section.key, thesis, extended, why)`` for the docs and the report.

    A value that depends on the section is shown as its function's docstring.
    """
    def shown(v: Any) -> str:
        return str(v.__doc__).strip() if callable(v) else str(v)
    return [(f"{sw.section}.{sw.key}", shown(sw.thesis), shown(sw.extended), sw.why)
            for sw in SWITCHES if section_name is None or sw.section == section_name]
