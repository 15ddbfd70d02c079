"""``python -m ink.bench <benchmark> ...``"""

from __future__ import annotations

import sys

from ink.bench import Parser, antmaze, continuous, ogbench, symbolic, writable
from ink.compose import USER_ERRORS, user_error


def main() -> None:
    ap = Parser(prog="python -m ink.bench", description=__doc__)
    sub = ap.add_subparsers(dest="bench", required=True)
    symbolic.add_arguments(sub.add_parser("symbolic", help="expected steps over W_h / W_v / W_hv"))
    continuous.add_arguments(sub.add_parser("continuous", help="InK samples to a goal on the continuous mazes"))
    antmaze.add_arguments(sub.add_parser("antmaze", help="the ant per pair class of AntMaze U (success, falls, samples)"))
    ogbench.add_arguments(sub.add_parser("ogbench", help="OGBench's tasks, its protocol (the ogbench extra)"))
    args = ap.parse_args()
    try:
        for flag in ("out", "plot"):
            writable(getattr(args, flag, None), f"--{flag}")
        {"symbolic": symbolic.main, "continuous": continuous.main, "antmaze": antmaze.main,
         "ogbench": ogbench.main}[args.bench](args)
    except USER_ERRORS as exc:
        print(f"error: {user_error(exc)}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:  # Ctrl-C: the table and --out come at the end, so nothing was written
        print("interrupted by SIGINT before the bench finished: no table, nothing written to --out", file=sys.stderr)
        sys.exit(130)


if __name__ == "__main__":
    main()
