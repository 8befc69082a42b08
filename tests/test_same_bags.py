"""Reorganising the code keeps behaviour: fresh runs give the bags recorded before it.

The baselines in ``tests/data/*.fingerprint.npz`` were recorded from the main branch before
the architecture change (issue 10: planner subpackage, bag layer, bringup package, shared
geometry, diagnostics codec) with what is now ``scripts/compare_runs.py --save BAG OUT.npz``. A fresh
run of the same shipped scenario must have, on every topic, the same messages at the same
log times and stamps, the same strings, and the same numbers: bit for bit, or, where a
shared helper changed only the rounding of a float, within 1e-9 relative on every sampled
message (see :mod:`artveh_sim.bag.fingerprint`).

The runs pin ``controller.backend: sparse``: the baselines were recorded with the sparse QP,
the default before the condensed form (issue 13) became it; the condensed form gives the
same optimum within the solver's tolerance, not bit for bit (``artveh_mpc`` tests compare
the two, closed loop included). They also pin ``fidelity: extended`` (issue 11): the shipped
paper_* files run the thesis as written (``fidelity: thesis``), the baselines were recorded
with our extensions, which ``extended`` (the default of a file without the key) keeps.

Re-record a baseline only for an intended change of behaviour, and say so in the commit.
"""
from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from artveh_sim.bag.fingerprint import compare

from graph_runs import SCENARIOS, run_scenario, write_scenario

pytestmark = pytest.mark.graph

DATA = Path(__file__).resolve().parent / "data"
#: Channels added to every bag since the baselines, listed explicitly: they must be in the new
#: bag, and every channel of the baseline must still be bit-identical (issue 17: the frames
#: the recorder derives from odometry and articulation).
NEW_TOPICS = frozenset({"/tf", "/tf_static"})
#: ... and per scenario: navigation under ``extended`` has the planner's drive requests (issue
#: 14: ``planner.back_up``), every one of them empty when, as here, it never backs up.
SCENARIO_NEW_TOPICS = {"paper_d_fig7a": frozenset({"/planner/drive"})}


@pytest.mark.parametrize("scenario", ["paper_c_circle_switching", "paper_d_fig7a"])
def test_shipped_scenario_gives_the_baseline_bag(scenario: str, tmp_path: Path) -> None:
    controller = yaml.safe_load((SCENARIOS / f"{scenario}.yaml").read_text()).get("controller", {})
    file = write_scenario(tmp_path / f"{scenario}.yaml", scenario, controller={**controller, "backend": "sparse"},
                          fidelity="extended")
    run = run_scenario(file, tmp_path / "run")
    assert run.returncode == 0, run.stderr + run.stdout
    diffs, rounding = compare(DATA / f"{scenario}.fingerprint.npz", run.out,
                              new_topics=NEW_TOPICS | SCENARIO_NEW_TOPICS.get(scenario, frozenset()))
    assert not diffs, "\n".join(diffs)
    if rounding:
        print(f"{scenario}: equal within 1e-9 but not bit for bit on {rounding}")
