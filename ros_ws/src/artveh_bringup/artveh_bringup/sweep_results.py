"""A sweep's results: the row log, the table, per-axis aggregates and the HTML report (ROS-free).

Rows are appended to ``results.jsonl`` as tasks finish (one JSON object a line: a sweep
killed at any moment keeps every finished row, and a torn last line is ignored), and
:func:`write_outputs` turns them into ``results.csv`` (one row per task, the latest row of
a task when it was rerun), ``aggregate.csv`` (per axis value and metric: n, mean, std, p5,
p50, p95 over the successful runs' finished tasks), ``success.csv`` (per axis value: tasks,
successes, rate and its 95 % Wilson interval, failed tasks) and ``index.html`` with the
figures (metric vs axis; the success rate over each pair of axes).
"""
from __future__ import annotations

import csv
import html
import itertools
import json
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["DEFAULT_METRICS", "aggregate", "read_rows", "success_table", "wilson", "write_outputs"]

#: Metrics shown in the figures and the terminal table when present (the spec may name others).
DEFAULT_METRICS = ("ed_rms_m", "ed_max_m", "eh_rms_rad", "min_clearance_m", "path_ratio", "goal_time_s",
                   "cmd_gamma_dot_rms_rad_s", "fallback_ticks")
#: z of the 95 % two-sided interval.
_Z95 = 1.959963984540054


def wilson(successes: int, n: int, z: float = _Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (``(nan, nan)`` for n = 0)."""
    if n == 0:
        return math.nan, math.nan
    p = successes / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, centre - half), min(1.0, centre + half)


def read_rows(path: Path) -> list[dict[str, Any]]:
    """The rows of ``results.jsonl``, the latest of each task (a torn last line is skipped)."""
    if not path.is_file():
        return []
    latest: dict[str, dict[str, Any]] = {}
    for line in path.read_text().splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(row, dict) and "task" in row:
            latest[row["task"]] = row
    return list(latest.values())


def _axes(rows: Sequence[dict[str, Any]]) -> list[str]:
    seen: dict[str, None] = {}
    for r in rows:
        for k in r:
            if k.startswith("axis."):
                seen[k[5:]] = None
    return list(seen)


def _numeric(v: Any) -> float | None:
    if isinstance(v, bool) or v is None:
        return float(v) if isinstance(v, bool) else None
    if isinstance(v, int | float):
        return float(v) if math.isfinite(v) else None
    return None


def _groups(rows: Sequence[dict[str, Any]], axis: str) -> list[tuple[str, float | None, list[dict[str, Any]]]]:
    """Rows per value of an axis, in the order of the axis' values (``index.<axis>``, else first seen)."""
    by: dict[str, list[dict[str, Any]]] = {}
    num: dict[str, float | None] = {}
    pos: dict[str, float] = {}
    for r in rows:
        label = str(r.get(f"axis.{axis}"))
        by.setdefault(label, []).append(r)
        num[label] = r.get(f"value.{axis}")
        idx = r.get(f"index.{axis}")
        pos[label] = float(idx) if isinstance(idx, int) else math.inf
    labels = sorted(by, key=lambda lb: pos[lb])  # stable: first seen where no index
    return [(lb, num[lb], by[lb]) for lb in labels]


def success_table(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per axis value: tasks, successes, rate, Wilson 95 % interval, failed tasks."""
    out = []
    for axis in _axes(rows):
        for label, _, grp in _groups(rows, axis):
            n = len(grp)
            k = sum(1 for r in grp if r.get("status") == "ok" and r.get("success"))
            lo, hi = wilson(k, n)
            out.append({"axis": axis, "value": label, "tasks": n, "successes": k, "rate": k / n if n else math.nan,
                        "ci_low": lo, "ci_high": hi, "failed_tasks": sum(1 for r in grp if r.get("status") != "ok")})
    return out


def _metric_names(rows: Sequence[dict[str, Any]]) -> list[str]:
    names: dict[str, None] = {}
    for r in rows:
        for k, v in r.items():
            if k.startswith("m_") and _numeric(v) is not None:
                names[k[2:]] = None
    return list(names)


def aggregate(rows: Sequence[dict[str, Any]], metrics: Iterable[str] | None = None) -> list[dict[str, Any]]:
    """Per axis value and metric, over the finished tasks: n, mean, std (ddof 0), p5, p50, p95."""
    ok = [r for r in rows if r.get("status") == "ok"]
    names = list(metrics) if metrics is not None else _metric_names(ok)
    out = []
    for axis in _axes(rows):
        for label, _, grp in _groups(ok, axis):
            for name in names:
                vals = np.array([x for r in grp if (x := _numeric(r.get(f"m_{name}"))) is not None])
                if vals.size == 0:
                    continue
                p5, p50, p95 = np.percentile(vals, [5, 50, 95])
                out.append({"axis": axis, "value": label, "metric": name, "n": int(vals.size),
                            "mean": float(vals.mean()), "std": float(vals.std()),
                            "p5": float(p5), "p50": float(p50), "p95": float(p95)})
    return out


def _write_csv(path: Path, rows: Sequence[dict[str, Any]]) -> None:
    cols: dict[str, None] = {}
    for r in rows:
        cols.update(dict.fromkeys(r))
    tmp = path.with_suffix(".tmp")
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(cols))
        w.writeheader()
        w.writerows(rows)
    tmp.replace(path)


def _figures(rows: Sequence[dict[str, Any]], agg: Sequence[dict[str, Any]], metrics: Sequence[str],
             out: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files: list[str] = []
    maps: list[str] = []
    axes = _axes(rows)
    for axis in axes:
        for name in metrics:
            pts = [a for a in agg if a["axis"] == axis and a["metric"] == name]
            if len(pts) < 2:
                continue
            fig, ax = plt.subplots(figsize=(5, 3.2))
            xs = np.arange(len(pts))
            mean = np.array([a["mean"] for a in pts])
            ax.fill_between(xs, [a["p5"] for a in pts], [a["p95"] for a in pts], alpha=0.25, label="p5-p95")
            ax.errorbar(xs, mean, yerr=[a["std"] for a in pts], marker="o", capsize=3, label="mean ± std")
            ax.set_xticks(xs, [a["value"] for a in pts], rotation=30 if len(pts) > 6 else 0, fontsize=7)
            ax.set_xlabel(axis)
            ax.set_ylabel(name)
            ax.legend(fontsize=7)
            fig.tight_layout()
            fname = f"fig_{axis}_{name}.png"
            fig.savefig(out / fname, dpi=90)
            plt.close(fig)
            files.append(fname)
    for a0, a1 in itertools.combinations(axes, 2):
        g0, g1 = _groups(rows, a0), _groups(rows, a1)
        rate = np.full((len(g1), len(g0)), np.nan)
        for i, (_, _, grp0) in enumerate(g0):
            for j, (l1, _, _) in enumerate(g1):
                cell = [r for r in grp0 if str(r.get(f"axis.{a1}")) == l1]
                if cell:
                    rate[j, i] = sum(1 for r in cell if r.get("status") == "ok" and r.get("success")) / len(cell)
        fig, ax = plt.subplots(figsize=(2.2 + 0.6 * len(g0), 1.4 + 0.3 * len(g1)))
        im = ax.imshow(rate, vmin=0, vmax=1, cmap="RdYlGn", aspect="auto", origin="lower")
        ax.set_xticks(range(len(g0)), [g[0] for g in g0], rotation=30, fontsize=7)
        ax.set_yticks(range(len(g1)), [g[0] for g in g1], fontsize=7)
        ax.set_xlabel(a0)
        ax.set_ylabel(a1)
        fig.colorbar(im, ax=ax, label="success rate")
        fig.tight_layout()
        fname = f"fig_success_{a0}_{a1}.png"
        fig.savefig(out / fname, dpi=90)
        plt.close(fig)
        maps.append(fname)
    return maps + files


def _html_table(rows: Sequence[dict[str, Any]]) -> str:
    if not rows:
        return "<p>(none)</p>"
    cols = list(rows[0])

    def cell(v: Any) -> str:
        return f"{v:.4g}" if isinstance(v, float) else html.escape(str(v))

    head = "".join(f"<th>{html.escape(c)}</th>" for c in cols)
    body = "".join("<tr>" + "".join(f"<td>{cell(r.get(c))}</td>" for c in cols) + "</tr>" for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def write_outputs(out: Path, title: str, metrics: Sequence[str] | None = None) -> dict[str, Any]:
    """Write results.csv, aggregate.csv, success.csv and index.html from ``results.jsonl``.

    Returns:
        ``rows``, ``success`` and ``aggregate`` (what was written).
    """
    rows = sorted(read_rows(out / "results.jsonl"), key=lambda r: str(r["task"]))
    succ = success_table(rows)
    agg = aggregate(rows)
    _write_csv(out / "results.csv", rows)
    _write_csv(out / "aggregate.csv", agg)
    _write_csv(out / "success.csv", succ)
    present = {a["metric"] for a in agg}
    shown = [m for m in (metrics or DEFAULT_METRICS) if m in present]
    figs = _figures(rows, agg, shown, out) if rows else []
    failed = [{"task": r["task"], **{k: v for k, v in r.items() if k.startswith("axis.")}, "error": r.get("error")}
              for r in rows if r.get("status") != "ok"]
    page = [f"<html><head><meta charset='utf-8'><title>{html.escape(title)}</title>",
            "<style>body{font-family:sans-serif} table{border-collapse:collapse;font-size:12px}"
            "td,th{border:1px solid #ccc;padding:2px 6px}</style></head><body>",
            f"<h1>Sweep {html.escape(title)}</h1><p>{len(rows)} tasks, {len(failed)} failed. "
            "Tables: <a href='results.csv'>results.csv</a>, <a href='aggregate.csv'>aggregate.csv</a>, "
            "<a href='success.csv'>success.csv</a>.</p>",
            "<h2>Success rate per axis value (95 % Wilson interval)</h2>", _html_table(succ),
            "<h2>Figures</h2>", *(f"<img src='{f}'>" for f in figs),
            "<h2>Failed tasks</h2>", _html_table(failed),
            "<h2>Aggregates</h2>", _html_table([a for a in agg if a["metric"] in shown]), "</body></html>"]
    (out / "index.html").write_text("\n".join(page))
    return {"rows": rows, "success": succ, "aggregate": agg}
