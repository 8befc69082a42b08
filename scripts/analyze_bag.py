#!/usr/bin/env python3
import artveh_env; artveh_env.enter()  # noqa: E702,I001 - must run first: re-executes in the project env

"""analyze_bag.py DIR [DIR ...] [--json FILE] [--plots DIR] [--twin NOSLIP_DIR]

Metrics and figures of recorded runs, from the bags alone (the scenario is attached to each
bag). Prints one table (a column per bag); ``--json`` writes
``{"schema": "artveh.metrics/1", "runs": [<metrics of each bag>], "twin": <path or null>}``;
``--plots`` writes the PNG figures of each run (``<bag name>_<figure>.png``) and, for several
bags or a twin, overlays (``overlay_paths.png``, ``overlay_series.png``). ``--twin`` names a
no-slip twin run: each bag's trajectory RMSE against it is reported.

Exit codes: 0 done; 2 a bag is missing, not a bag, or has no readable data (one line on
stderr, no traceback); 1 an unexpected failure (one line; ARTVEH_DEBUG=1 shows the traceback).
A bag whose recorder was killed is analysed up to its last complete chunk (noted in the table).
"""

import argparse
import json
import sys
from pathlib import Path

EXIT_BAD_BAG = 2
EXIT_FAILURE = 1


def _titles(runs) -> list[str]:  # noqa: ANN001
    names = [r.name for r in runs]
    if len(set(names)) == len(names):
        return names
    return [f"{r.name} [{r.path.name}]" for r in runs]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="analyze_bag.py",
        description="Metrics and figures of artveh runs from their bags.",
    )
    parser.add_argument("bags", nargs="+", metavar="DIR", help="bag directories (rosbag2 + MCAP)")
    parser.add_argument("--json", metavar="FILE", type=Path, help="write the metrics as JSON")
    parser.add_argument("--plots", metavar="DIR", type=Path, help="write PNG figures into DIR")
    parser.add_argument("--twin", metavar="NOSLIP_DIR", help="no-slip twin run for the trajectory RMSE")
    args = parser.parse_args(argv)

    from artveh_sim.analysis import BagReadError, compute_metrics, format_table, load_run

    try:
        runs = [load_run(d) for d in args.bags]
        twin = load_run(args.twin) if args.twin else None
    except BagReadError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_BAG

    metrics = [compute_metrics(r, twin=twin) for r in runs]
    print(format_table(metrics, _titles(runs)))

    if args.json is not None:
        from artveh_sim.analysis import METRICS_SCHEMA

        doc = {
            "schema": METRICS_SCHEMA,
            "runs": [m.to_dict() for m in metrics],
            "twin": str(twin.path) if twin is not None else None,
        }
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n", encoding="utf-8")
        print(f"metrics: {args.json}")

    if args.plots is not None:
        from artveh_sim.analysis import write_figures, write_overlay

        files: list[Path] = []
        used: set[str] = set()
        for r in runs:
            prefix = r.path.name
            while prefix in used:
                prefix += "_"
            used.add(prefix)
            files += write_figures(r, args.plots, prefix=prefix)
        group = runs + ([twin] if twin is not None else [])
        if len(group) > 1:
            files += write_overlay(group, args.plots)
        print(f"figures: {len(files)} PNG files in {args.plots}")
    return 0


if __name__ == "__main__":
    artveh_env.run_main(main, EXIT_FAILURE)
