"""``python -m replay TRACE.mcap`` prints a summary of an InK trace."""

from __future__ import annotations

import argparse
import sys

from ink.trace import TraceError, read_trace
from replay.summary import summarize


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m replay", description=__doc__)
    ap.add_argument("trace", help="an .mcap trace written by `python -m ink.run` (e.g. logs/run.mcap)")
    args = ap.parse_args(argv)
    try:
        trace = read_trace(args.trace)
    except TraceError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(summarize(trace, args.trace))
    return 0


if __name__ == "__main__":
    import signal

    signal.signal(signal.SIGPIPE, signal.SIG_DFL)  # `python -m replay t.mcap | head` ends quietly
    sys.exit(main())
