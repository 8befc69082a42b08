#!/usr/bin/env python3
import artveh_env; artveh_env.enter()  # noqa: E702,I001 - must run first: re-executes in the project env

"""recover_bag.py DIR [--out NEW]: a complete, indexed copy of a bag whose recorder was killed.

A killed recorder (SIGKILL, power loss) leaves an MCAP file without summary and footer, maybe
with a torn last chunk: artveh's own readers (analyze_bag.py, replay_bag.py,
artveh_sim.bag.reader) read it up to its last complete chunk, but rosbags, ``ros2 bag`` and
the mcap library's indexed reader need the summary. This command reads every complete
record (skipping damaged chunks) and writes a new bag (default ``DIR.recovered``) with the
same schemas, channels, messages, attachments (the scenario) and metadata, a summary, and a
matching metadata.yaml: readable by every tool. The original is left as it is.

Exit codes: 0 recovered (the problems found are listed); 2 not a bag, nothing readable, or
the output exists (one line on stderr, no traceback).
"""

import argparse
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="recover_bag.py",
                                     description="A complete, indexed copy of a bag whose recorder was killed.",
                                     epilog="Exit codes: 0 recovered, 2 invalid input or nothing readable.")
    parser.add_argument("bag", type=Path, help="the damaged bag directory (or its .mcap file)")
    parser.add_argument("--out", type=Path, help="the new bag directory (default: DIR.recovered; must not exist)")
    args = parser.parse_args(argv)

    from artveh_sim.bag.errors import BagReadError, BagWriterError
    from artveh_sim.bag.reader import read_raw_bag
    from artveh_sim.bag.recovery import recover_bag

    try:
        raw = read_raw_bag(args.bag)
        if not raw.messages:
            artveh_env.fail(f"{args.bag}: no readable message to recover ({'; '.join(raw.problems) or 'empty'})")
        out = recover_bag(args.bag, args.out)
    except (BagReadError, BagWriterError) as exc:
        artveh_env.fail(str(exc))
    except OSError as exc:
        artveh_env.fail(f"{args.bag}: {exc.strerror or exc}")
    for problem in raw.problems:
        print(f"found: {problem}")
    print(f"recovered {len(raw.messages)} messages on {len(raw.channels)} topics"
          f"{' (the bag was complete)' if raw.complete else ''}")
    print(f"bag: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
