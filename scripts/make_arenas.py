#!/usr/bin/env python3
import artveh_env; artveh_env.enter()  # noqa: E702,I001 - must run first: re-executes in the project env

"""make_arenas.py FAMILY N --seed S --out DIR [--margin M] [--force]

Writes N generated navigation arenas of a family as scenario files ``DIR/<family>_<seed>.yaml``
with seeds S, S+1, ..., S+N-1 (each file can be made again from its seed alone; the seed is
also the scenario's sensor seed). Families (``artveh_sim.arenas``; each module's docstring
states the feasibility it guarantees for the scenario's vehicle): forest, u_trap, corridor,
rooms. Every file is validated as a scenario before it is written; run one with
``scripts/run_scenario.py DIR/<family>_<seed>.yaml``.

Exit codes: 0 written; 2 bad arguments or an existing file without ``--force`` (one line on
stderr, no traceback); 1 an unexpected failure (one line; ARTVEH_DEBUG=1 shows the traceback).
"""

import argparse
import dataclasses
import sys
from pathlib import Path

EXIT_BAD_INPUT = 2
EXIT_FAILURE = 1


def main(argv: list[str] | None = None) -> int:
    from artveh_sim.arenas import FAMILIES

    parser = artveh_env.OneLineParser(prog="make_arenas.py",
                                      description="Generate navigation arenas as scenario files.")
    parser.add_argument("family", metavar="FAMILY", help=f"one of: {', '.join(FAMILIES)}")
    parser.add_argument("n", metavar="N", help="number of arenas (>= 1)")
    parser.add_argument("--seed", metavar="S", default="0", help="seed of the first arena (>= 0, default 0)")
    parser.add_argument("--out", metavar="DIR", type=Path, required=True, help="output directory (made if missing)")
    parser.add_argument("--margin", metavar="M", help="clearance the guarantees leave [m] (default: d_min, 1.0)")
    parser.add_argument("--force", action="store_true", help="overwrite existing files")
    args = parser.parse_args(argv)

    import yaml

    from artveh_model.errors import ScenarioError
    from artveh_model.scenario import parse_scenario
    from artveh_sim.arenas import ArenaError, ArenaSpec, arena_yaml, make_arena

    if args.family not in FAMILIES:
        parser.error(f"unknown family {args.family!r} (one of: {', '.join(FAMILIES)})")
    n = _integer(parser, "N", args.n, 1)
    seed = _integer(parser, "--seed", args.seed, 0)
    spec = ArenaSpec()
    if args.margin is not None:
        try:
            margin = float(args.margin)
        except ValueError:
            parser.error(f"--margin must be a number, got {args.margin!r}")
        if not margin >= 0 or margin == float("inf"):
            parser.error(f"--margin must be finite and >= 0, got {args.margin!r}")
        spec = dataclasses.replace(spec, margin=margin)
    if args.out.exists() and not args.out.is_dir():
        parser.error(f"--out {args.out} exists and is not a directory")
    targets = [args.out / f"{args.family}_{seed + i}.yaml" for i in range(n)]
    if not args.force:
        existing = [t for t in targets if t.exists()]
        if existing:
            parser.error(f"{existing[0]} exists (and {len(existing) - 1} more); use --force to overwrite")
    args.out.mkdir(parents=True, exist_ok=True)
    for i, target in enumerate(targets):
        try:
            arena = make_arena(args.family, seed + i, spec)
            text = arena_yaml(arena)
            parse_scenario(yaml.safe_load(text), str(target))
        except (ArenaError, ScenarioError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            return EXIT_BAD_INPUT
        target.write_text(text, encoding="utf-8")
    print(f"wrote {n} {args.family} arena{'s' if n > 1 else ''} (seeds {seed}..{seed + n - 1}) to {args.out}")
    return 0


def _integer(parser: argparse.ArgumentParser, name: str, text: str, lowest: int) -> int:
    try:
        value = int(text)
    except ValueError:
        parser.error(f"{name} must be an integer, got {text!r}")
    if value < lowest:
        parser.error(f"{name} must be >= {lowest}, got {value}")
    return value


if __name__ == "__main__":
    artveh_env.run_main(main, EXIT_FAILURE)
