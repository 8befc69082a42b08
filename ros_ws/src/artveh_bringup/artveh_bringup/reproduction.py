"""Running the thesis scenarios for the report: which ones, in what order, several at a time.

Each run is ``run_scenario`` in its own process (on its own leased ROS domain), its output
in ``<runs dir>/<name>.log``; a progress line is printed per finished run and a ticker line
every 30 s; each bag is read (:func:`.report.load_record`) as soon as its run ends, while
the others go on. The selection and ordering are pure functions (:func:`select_scenarios`,
:func:`longest_first`, :func:`progress_percent`).
"""
from __future__ import annotations

import contextlib
import json
import queue
import re
import shutil
import subprocess
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .executables import executable_command
from .report import RunRecord, load_record, paper_of, thesis_scenarios
from .report.records import COLLISION_EXIT, has_bag

__all__ = [
    "PAPER_KEYS",
    "core_records",
    "fixed_controller_study",
    "study_scenarios",
    "variant_scenarios",
    "Reproduction",
    "SelectionError",
    "fmt_minutes",
    "longest_first",
    "progress_percent",
    "reusable",
    "select_scenarios",
]

#: ``--only`` names of the papers.
PAPER_KEYS = {"paper_a": "A", "paper_b": "B", "paper_c": "C", "paper_d": "D"}
#: Wall seconds between two ticker lines [s].
TICKER_INTERVAL_S = 30.0
_PROGRESS = re.compile(r"t =\s*([\d.]+) / (\d+) s \(\s*(\d+)%\)")


class SelectionError(ValueError):
    """``--only`` names something that is neither a paper nor a shipped thesis scenario."""


def fmt_minutes(s: float) -> str:
    """Seconds as ``m:ss``."""
    m, sec = divmod(int(round(s)), 60)
    return f"{m}:{sec:02d}"


def select_scenarios(shipped: Iterable[str], only: str | None) -> tuple[list[str], list[str]]:
    """The thesis scenarios to run and the papers to report.

    Args:
        shipped: Names of the shipped scenarios.
        only: ``--only``: comma-separated papers (``paper_a``..``paper_d``) and/or scenario
            names; None: every thesis scenario, every paper.

    Returns:
        (scenario names, sorted; paper keys ``"A"``..``"D"``, sorted).

    Raises:
        SelectionError: a name that is neither a paper nor a shipped thesis scenario.
    """
    shipped = list(shipped)
    names = thesis_scenarios(shipped)
    if not only:
        return names, ["A", "B", "C", "D"]
    picked: list[str] = []
    papers: list[str] = []
    for w in (w.strip() for w in only.split(",")):
        if not w:
            continue
        if w.lower() in PAPER_KEYS:
            key = PAPER_KEYS[w.lower()]
            picked += [n for n in names if paper_of(n) == key]
            papers.append(key)
        elif w in shipped:
            found = paper_of(w)
            if found is None:
                raise SelectionError(f"--only: {w} is not a thesis scenario")
            picked.append(w)
            papers.append(found)
        else:
            raise SelectionError(f"--only: '{w}' is neither a paper ({', '.join(PAPER_KEYS)}) nor a shipped "
                                 f"thesis scenario ({', '.join(names)})")
    return sorted(dict.fromkeys(picked)), sorted(dict.fromkeys(papers))


def longest_first(durations: Mapping[str, float]) -> list[str]:
    """Scenario names by decreasing duration, then name: the shortest makespan on a pool."""
    return sorted(durations, key=lambda n: (-durations[n], n))


def progress_percent(line: str) -> str | None:
    """``"42%"`` from a run's progress line (``t = ... / ... s ( 42%)``), else None."""
    m = _PROGRESS.search(line)
    return f"{m.group(3)}%" if m else None


def reusable(d: Path) -> bool:
    """A run directory with a bag and a summary of a run that did not fail (``--reuse``)."""
    sj = d / "summary.json"
    if not (sj.is_file() and has_bag(d)):
        return False
    try:
        return json.loads(sj.read_text()).get("outcome") not in ("failed", "interrupted", None)
    except (OSError, ValueError):
        return False


@dataclass
class _Finished:
    """A run that ended (or was reused), waiting to be read."""

    name: str
    out_dir: Path
    exit_code: int | None
    wall_s: float | None
    error: str | None
    reused: bool


@dataclass
class Reproduction:
    """Runs scenarios ``jobs`` at a time into ``runs_dir/<name>`` and reads each into a record.

    Attributes:
        runs_dir: One directory per scenario, plus ``<name>.log``.
        jobs: Runs at a time.
        reuse: Keep a run whose bag and summary exist (:func:`reusable`).
        say: Receives the progress lines.
        compose: Run each graph with ``run_scenario --compose`` (the lockstep's nodes in one
            container: the same bags, less time).
        records: The records read so far, by name.
        runs_wall_s: Wall time from the first run's start to the last one's end [s].
    """

    runs_dir: Path
    jobs: int
    reuse: bool = False
    say: Callable[[str], None] = print
    compose: bool = False
    records: dict[str, RunRecord] = field(default_factory=dict)
    runs_wall_s: float = 0.0

    def __post_init__(self) -> None:
        self._lock = threading.Lock()
        self._done: list[str] = []
        self._running: dict[str, str] = {}
        self._loads: queue.Queue[_Finished | None] = queue.Queue()
        self._stopping = threading.Event()
        self._total = 0
        self._t_start = time.monotonic()

    def _finished(self, name: str, line: str) -> None:
        with self._lock:
            self._done.append(name)
            self._running.pop(name, None)
            self.say(f"[{len(self._done):2d}/{self._total}] {name:<28s} {line}")

    def _run_one(self, name: str) -> None:
        if self._stopping.is_set():
            return
        d = self.runs_dir / name
        if self.reuse and reusable(d):
            self._finished(name, "reused (bag and summary.json exist)")
            self._loads.put(_Finished(name, d, None, None, None, True))
            return
        if d.exists():
            shutil.rmtree(d)
        log_path = self.runs_dir / f"{name}.log"
        cmd = executable_command("artveh_bringup", "run_scenario",
                                 [name, "--out", str(d), *(["--compose"] if self.compose else [])])
        t0 = time.monotonic()
        with self._lock:
            self._running[name] = "starting"
        error = None
        rc: int | None
        try:
            with open(log_path, "w") as log:
                proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                        stdin=subprocess.DEVNULL, bufsize=1)
                assert proc.stdout is not None
                for line in proc.stdout:
                    log.write(line)
                    pct = progress_percent(line)
                    if pct:
                        with self._lock:
                            self._running[name] = pct
                    if line.startswith("error:"):
                        error = line.strip()[len("error:"):].strip()
                rc = proc.wait()
        except OSError as exc:
            rc, error = None, f"could not start run_scenario.py: {exc}"
        wall = time.monotonic() - t0
        summary = None
        with contextlib.suppress(OSError, ValueError):
            summary = json.loads((d / "summary.json").read_text())
        collided = rc == COLLISION_EXIT and summary is not None and summary.get("outcome") == "collision"
        if (rc == 0 or collided) and summary is not None and summary.get("outcome") not in ("failed", "interrupted"):
            self._finished(name, f"{summary.get('outcome')} at t = {summary.get('sim_time', 0):.1f} s, wall "
                                 f"{wall:.1f} s ({summary.get('real_time_factor')}x real time)")
        else:
            why = (summary or {}).get("failure") or error or "no summary.json"
            self._finished(name, f"FAILED (exit {rc}) after {wall:.1f} s: {why} (log: {log_path})")
            if error is None and rc not in (0, None):
                error = f"run_scenario.py exited with code {rc}"
        self._loads.put(_Finished(name, d, rc, wall, error, False))

    def _run_safely(self, name: str) -> None:
        try:
            self._run_one(name)
        except Exception as exc:  # noqa: BLE001 - one broken run must not lose the others
            self._finished(name, f"FAILED: {type(exc).__name__}: {exc}")
            self._loads.put(_Finished(name, self.runs_dir / name, None, None, f"{type(exc).__name__}: {exc}", False))

    def _loader(self) -> None:
        # Reads each bag as soon as its run ends, while the other runs go on.
        while True:
            item = self._loads.get()
            if item is None:
                return
            try:
                rec = load_record(item.name, item.out_dir, exit_code=item.exit_code, wall_s=item.wall_s,
                                  error=item.error, reused=item.reused)
            except Exception as exc:  # noqa: BLE001 - load_record reports bad bags itself; this is a last guard
                rec = RunRecord(item.name, item.out_dir, item.exit_code, item.wall_s, None,
                                f"could not be read: {exc}", item.reused)
            with self._lock:
                self.records[item.name] = rec

    def _ticker(self, stop: threading.Event) -> None:
        while not stop.wait(TICKER_INTERVAL_S):
            with self._lock:
                if self._running:
                    self.say(f"[reproduce] {fmt_minutes(time.monotonic() - self._t_start)} elapsed, "
                             f"{len(self._done)}/{self._total} done; running: "
                             + ", ".join(f"{n} {p}" for n, p in self._running.items()))

    def run(self, order: Sequence[str]) -> bool:
        """Run ``order`` (in that order, ``jobs`` at a time) and read every bag.

        Returns:
            True when every run ended; False when the user interrupted (the running
            ``run_scenario`` processes got the SIGINT too and stop cleanly; nothing is read).
        """
        self._total = len(order)
        self._t_start = time.monotonic()
        self.runs_dir.mkdir(parents=True, exist_ok=True)
        load_thread = threading.Thread(target=self._loader, name="loader", daemon=True)
        load_thread.start()
        stop = threading.Event()
        tick = threading.Thread(target=self._ticker, args=(stop,), daemon=True)
        tick.start()
        pool = ThreadPoolExecutor(max_workers=self.jobs)
        try:
            for f in [pool.submit(self._run_safely, n) for n in order]:
                f.result()
        except KeyboardInterrupt:
            self._stopping.set()
            self.say("[reproduce] interrupted: waiting for the running scenarios to stop; no report written")
            pool.shutdown(wait=True, cancel_futures=True)
            return False
        finally:
            stop.set()
        pool.shutdown(wait=True)
        self.runs_wall_s = time.monotonic() - self._t_start
        self.say(f"[reproduce] all runs ended after {fmt_minutes(self.runs_wall_s)}; reading the remaining bags")
        self._loads.put(None)
        load_thread.join()
        return True


# ----------------------------------------------------------------------------- core-engine runs (issue 11)


def variant_scenarios(records: Mapping[str, RunRecord]) -> dict[str, dict]:
    """Every read run with a controller or planner, under the other fidelity, as scenario data.

    Returns:
        ``<name>+<fidelity>`` (:func:`.report.fidelity.variant_name`) -> the scenario's data
        (``Scenario.with_fidelity``, renamed). Open-loop runs without a goal have no switch, and a
        run on estimates (``estimation`` other than ``truth``) is no experiment of the thesis, which has
        no estimator: none for those.
    """
    from .report.fidelity import is_variant, variant_name

    out: dict[str, dict] = {}
    for name, rec in sorted(records.items()):
        sc = rec.run.scenario if rec.run is not None else None
        if sc is None or is_variant(name) or (sc.controller.type == "open_loop" and sc.goal is None):
            continue
        if getattr(sc, "estimation", "truth") != "truth":  # not a thesis experiment (it has no estimator)
            continue
        other = "extended" if sc.fidelity == "thesis" else "thesis"
        vname = variant_name(name, other)
        data = sc.with_fidelity(other).model_dump(exclude_unset=True)
        data["name"] = vname
        out[vname] = data
    return out


def study_scenarios(base: Any, speeds: Sequence[float], duration: float,
                    fidelities: Sequence[str] = ("thesis", "extended")) -> dict[tuple[str, int, float], dict]:
    """Paper C's fixed-controller study: the base scenario with one controller fixed, one constant speed.

    Args:
        base: The Paper C scenario (its circle, slip schedule, rear slip, vehicle).
        speeds: Constant speeds [m/s].
        duration: Simulated time of each run [s].
        fidelities: Fidelities to run.

    Returns:
        (fidelity, controller, speed) -> scenario data.
    """
    out = {}
    raw = base.model_dump(exclude_unset=True)
    for fid in fidelities:
        for i in range(1, 13):
            for v in speeds:
                d = {**raw, "name": f"{base.name}+fixed{i}_v{v:g}_{fid}", "fidelity": fid, "speed": float(v),
                     "duration": float(duration),
                     "controller": {**raw.get("controller", {}), "type": "single", "table": "paper_c", "index": i}}
                out[(fid, i, float(v))] = d
    return out


def _core_job(key: Any, data: dict, keep_run: bool) -> tuple[Any, Any, Any, dict | None, str | None]:
    """One core-engine run (in a worker process): (key, RunData or None, RunMetrics, summary, error)."""
    try:
        from artveh_model.scenario import Scenario
        from artveh_sim.analysis import compute_metrics

        from .core_run import core_run_data, run_core
        from .outcome import ending_of_plant

        sc = Scenario.model_validate(data)
        run = run_core(sc)
        rd = core_run_data(run)
        m = compute_metrics(rd)
        ended = ending_of_plant(run.end_reason)
        summary = {"scenario": sc.name, "outcome": "collision" if getattr(m, "collided", False) else ended,
                   "ended": ended, "failure": None, "sim_time": run.sim_s, "wall_time": round(run.wall_s, 2),
                   "cpu_time": round(run.cpu_s, 2), "real_time_factor": round(run.real_time_factor, 1),
                   "engine": "core"}
        return key, (rd if keep_run else None), m, summary, None
    except Exception as exc:  # noqa: BLE001 - one broken run is reported, the others go on
        return key, None, None, None, f"{type(exc).__name__}: {exc}"


def _run_core_jobs(jobs: int, items: Mapping[Any, dict], keep_run: bool,
                   say: Callable[[str], None], what: str) -> dict[Any, tuple[Any, Any, dict | None, str | None]]:
    from concurrent.futures import ProcessPoolExecutor, as_completed

    out = {}
    t0 = time.monotonic()
    with ProcessPoolExecutor(max_workers=max(1, jobs)) as pool:
        futs = [pool.submit(_core_job, k, d, keep_run) for k, d in items.items()]
        for n, f in enumerate(as_completed(futs), 1):
            k, rd, m, summary, err = f.result()
            out[k] = (rd, m, summary, err)
            if n % 12 == 0 or n == len(futs):
                say(f"[reproduce] {what}: {n}/{len(futs)} core runs, {fmt_minutes(time.monotonic() - t0)}")
    return out


def core_records(scenarios: Mapping[str, dict], jobs: int, say: Callable[[str], None] = print) -> dict[str, RunRecord]:
    """Run scenario data on the core engine, ``jobs`` processes at a time, as report records (no bag)."""
    res = _run_core_jobs(jobs, scenarios, True, say, "other-fidelity runs")
    recs = {}
    for name, (rd, m, summary, err) in res.items():
        wall = summary.get("wall_time") if summary else None
        recs[name] = RunRecord(name, Path(f"core:{name}"), None, wall, summary, err, False, rd, m)
    return recs


def fixed_controller_study(base: Any, jobs: int, speeds: Sequence[float] = (1.0, 2.0, 3.0), duration: float = 400.0,
                           say: Callable[[str], None] = print) -> list[Any]:
    """Paper C's 12 controllers fixed, at each speed, under both fidelities (core engine).

    Returns:
        :class:`.report.fidelity.StudyRow` per run, sorted (fidelity, controller, speed).
    """
    from artveh_model.scenario import Scenario
    from artveh_mpc.bank import design_speed
    from artveh_mpc.selector import paper_c_regions

    from .report.fidelity import StudyRow

    items = study_scenarios(base, speeds, duration)
    res = _run_core_jobs(jobs, items, False, say, "fixed-controller study")
    rows = []
    for (fid, i, v), (_, m, summary, err) in sorted(res.items()):
        c = Scenario.model_validate(items[(fid, i, v)]).controller
        v0 = design_speed(paper_c_regions()[i - 1], c.design_speed_rule or "centre")
        if m is None or summary is None:
            rows.append(StudyRow(fid, i, v, v0, None, None, f"failed: {err}", True, None))
            continue
        early = summary["outcome"] != "duration" and float(summary["sim_time"]) < duration - 1.0
        rows.append(StudyRow(fid, i, v, v0, m.ed_rms_m, m.ed_max_m, str(summary["outcome"]), early,
                             m.max_abs_gamma_rad))
    return rows
