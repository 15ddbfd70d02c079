"""``python -m ink.bench <benchmark> ...``"""

from __future__ import annotations

import argparse

from ink.bench import symbolic


def main() -> None:
    ap = argparse.ArgumentParser(prog="python -m ink.bench", description=__doc__)
    sub = ap.add_subparsers(dest="bench", required=True)
    symbolic.add_arguments(sub.add_parser("symbolic", help="expected steps over W_h / W_v / W_hv"))
    args = ap.parse_args()
    if args.bench == "symbolic":
        symbolic.main(args)


if __name__ == "__main__":
    main()
