#!/usr/bin/env python3
import artveh_env; artveh_env.enter()  # noqa: E702,I001 - must run first: re-executes in the project env

"""compare_runs.py A B [--rtol R] | compare_runs.py --save BAG OUT.npz

Whether two recorded runs are the same behaviour, topic by topic (``artveh_sim.bag.fingerprint``):
the same messages at the same log times and stamps, the same strings, and the same numbers,
bit for bit or within ``--rtol`` relative on every 10th message (a change of a float's
rounding, not of behaviour); measured solve and update times never count. A or B may also be
a saved fingerprint (``.npz``, what ``--save`` writes). When both runs have a ``summary.json``,
their provenance (commit, library versions, OpenBLAS kernel, RMW) and seeds are compared too:
a lockstep run made again with the same of these gives the same bits.

Typical use: ``scripts/run_scenario.py RUN/scenario.yaml --out AGAIN`` (the effective scenario
a run saved, its seed inside), then ``scripts/compare_runs.py RUN AGAIN``.

Exit codes: 0 the same behaviour; 1 they differ (each difference a line); 2 bad input (not a
bag or fingerprint, an incomplete bag: one line on stderr, no traceback).
"""

import json
import sys
from pathlib import Path
from typing import Any

EXIT_SAME, EXIT_DIFFERENT, EXIT_BAD_INPUT = 0, 1, 2


def _fingerprint(path: Path) -> Any:
    """The fingerprint of a run directory; exits 2 on bad input."""
    from artveh_sim.bag.fingerprint import fingerprint

    if not path.is_dir() or not (path / "metadata.yaml").is_file():
        artveh_env.fail(f"{path}: not a bag directory (no metadata.yaml) nor a .npz fingerprint")
    try:
        return fingerprint(path)
    except Exception as exc:  # noqa: BLE001 - rosbags' errors have no common base: one line, exit 2
        artveh_env.fail(f"{path}: not readable as a complete bag ({type(exc).__name__}: {exc}); "
                        "a killed recorder's bag: scripts/recover_bag.py first")
    raise AssertionError("unreachable")


def _prints(path: Path) -> tuple[Any, Any]:
    """(meta, summaries) of a run directory or a saved fingerprint; exits 2 on bad input."""
    from artveh_sim.bag.fingerprint import as_baseline, load

    if path.is_file() and path.suffix == ".npz":
        try:
            return load(path)
        except (OSError, ValueError, KeyError) as exc:
            artveh_env.fail(f"{path}: not a saved fingerprint ({exc})")
    return as_baseline(_fingerprint(path))


def _summary(path: Path) -> dict[str, Any] | None:
    try:
        return json.loads((path / "summary.json").read_text())
    except (OSError, ValueError):
        return None


def _provenance_lines(a: dict[str, Any], b: dict[str, Any]) -> list[str]:
    """What differs between the two runs' seeds and provenance, one line each."""
    out = []
    if a.get("seed") != b.get("seed"):
        out.append(f"seed: {a.get('seed')} vs {b.get('seed')}")
    pa, pb = a.get("provenance") or {}, b.get("provenance") or {}
    if not pa or not pb:
        return out + ["provenance: not in both summaries (a run of before 2026-12-24)"]
    for key in ("commit", "dirty", "python", "openblas_coretype", "rmw", "machine"):
        if pa.get(key) != pb.get(key):
            out.append(f"{key}: {pa.get(key)} vs {pb.get(key)}")
    la, lb = pa.get("libraries") or {}, pb.get("libraries") or {}
    for name in sorted(set(la) | set(lb)):
        if la.get(name) != lb.get(name):
            out.append(f"{name}: {la.get(name)} vs {lb.get(name)}")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = artveh_env.OneLineParser(prog="compare_runs.py",
                                  description="Whether two recorded runs are the same behaviour.")
    ap.add_argument("a", type=Path, help="a run's bag directory, or a saved fingerprint (.npz)")
    ap.add_argument("b", type=Path, help="the other (with --save: the .npz to write)")
    ap.add_argument("--rtol", type=float, default=1e-9,
                    help="relative tolerance of the sampled numbers when not bit for bit (default 1e-9)")
    ap.add_argument("--save", action="store_true", help="write A's fingerprint to B (.npz) instead")
    args = ap.parse_args(argv)
    if not args.rtol >= 0:
        ap.error(f"--rtol must be >= 0 (got {args.rtol})")

    from artveh_sim.bag.fingerprint import compare_prints, save

    if args.save:
        if args.b.suffix != ".npz":
            ap.error(f"--save writes a .npz file (got {args.b})")
        prints = _fingerprint(args.a)
        try:
            save(prints, args.b)
        except OSError as exc:
            artveh_env.fail(f"{args.b}: {exc.strerror or exc}")
        print(f"fingerprint of {args.a}: {args.b}")
        return EXIT_SAME
    meta_a, sums_a = _prints(args.a)
    meta_b, sums_b = _prints(args.b)
    diffs, rounding = compare_prints(meta_a, sums_a, meta_b, sums_b, args.rtol)
    topics = sorted(set(meta_a) | set(meta_b))
    print(f"{args.a} (the baseline) against {args.b} (the new bag)")
    print(f"{len(topics)} topics: {len(topics) - len({d.split(':', 1)[0] for d in diffs})} the same"
          + (f" ({len(rounding)} within {args.rtol:g}, not bit for bit: {', '.join(rounding)})" if rounding else ""))
    for d in diffs:
        print(f"differs: {d}")
    sa, sb = _summary(args.a), _summary(args.b)
    if sa is not None and sb is not None:
        lines = _provenance_lines(sa, sb)
        print("provenance: the same" if not lines else "provenance differs: " + "; ".join(lines))
    print("the same behaviour" if not diffs else "different behaviour")
    return EXIT_SAME if not diffs else EXIT_DIFFERENT


if __name__ == "__main__":
    sys.exit(main())
