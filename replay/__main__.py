"""``python -m replay``: read, re-plan, view and reproduce InK traces.

    python -m replay logs/run.mcap                                   a summary (also: summary TRACE)
    python -m replay compare TRACE... --planners dstar astar bwts    offline re-evaluation (open and closed loop)
    python -m replay view logs/run.mcap [--save out.rrd]             the rerun view
    python -m replay reproduce logs/run.mcap                         re-execute and compare the message streams

compare and reproduce first print one line per package whose installed version differs from the
one the trace recorded. Exit status: 0; 1 when reproduce diverged or a compare candidate failed (its
rows say FAILED, the other candidates' rows, table and --out stand); 2 bad input (a file, a flag).
"""

from __future__ import annotations

import argparse
import json
import sys

from ink.compose import USER_ERRORS, user_error
from ink.trace import TraceError

COMMANDS = ("summary", "compare", "view", "reproduce")


def _summary(args: argparse.Namespace) -> int:
    from ink.trace import read_trace
    from replay.summary import summarize

    trace = read_trace(args.trace)
    if trace.warning:
        print(trace.warning, file=sys.stderr)
    print(summarize(trace, args.trace))
    return 0


def _compare(args: argparse.Namespace) -> int:
    from ink.versions import change_lines
    from replay import compare as C
    from replay import report as R
    from replay.rebuild import load, trace_paths

    _outputs(("--out", args.out), ("--plot", args.plot), ("--save", args.save))
    args.view = args.view or bool(args.save)  # --save is where the view goes
    if args.view and not args.save:
        _display_or_exit()
    records = [load(p) for p in trace_paths(args.traces)]
    planners = args.planners or sorted({r.planner_name for r in records})
    overrides = C.candidate_overrides(args.set, planners)  # unknown names, keys and values: exit 2, before any work
    for r in records:
        for warning in r.warnings():
            print(warning, file=sys.stderr)
    for line in change_lines({r.path: r.trace.metadata.get("versions", {}) for r in records}):
        print(line, file=sys.stderr)
    modes = [m for m in C.MODES if m in args.modes]
    paths: dict | None = {} if args.view else None
    rows = C.compare(records, planners, overrides, modes, args.lowlevel, paths=paths, seconds=args.time_limit)
    print(R.format_table(rows))
    failed = C.errors(rows)
    if failed:
        runs = len({(r.trace, r.planner, r.mode, tuple(r.candidate_options)) for r in rows if r.mode != "recorded"})
        print(f"error: {len(failed)} of {runs} candidate runs failed "
              f"({', '.join(sorted({r.planner for r in failed}))}: the FAILED rows); the other rows stand", file=sys.stderr)
    for line in R.open_loop_gaps(rows):
        print(line)
    for line in R.format_paired(rows):
        print(line)
    divergences = R.divergence_lines(rows)
    if len(divergences) <= 20:
        print("\n".join(divergences)) if divergences else None
    else:
        print(f"  {len(divergences)} first divergences (one per trace, goal and candidate): in --out" if args.out else
              f"  {len(divergences)} first divergences (one per trace, goal and candidate): --out FILE.json lists them")
    if args.out:
        with open(args.out, "w") as f:
            json.dump(C.rows_json(rows), f, indent=2)
        print(f"wrote {args.out}")
    if args.plot:
        R.plot(rows, args.plot)
        print(f"wrote {args.plot}")
    if args.view:
        from replay.view import compare_view

        compare_view(records, paths or {}, save=args.save)
    return 1 if failed else 0


def _outputs(*flags: tuple[str, str | None]) -> None:
    """Every output path checked before any work (a missing parent directory is made): one line, exit 2."""
    from ink.bench import writable

    for flag, path in flags:
        writable(path, flag)


def _display_or_exit() -> None:
    """Opening rerun's viewer needs a display: without one, say what to do instead (exit 2) rather
    than let the viewer fail after the work."""
    import os

    from ink.config import ConfigError

    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise ConfigError("no display to open rerun's viewer on (DISPLAY and WAYLAND_DISPLAY are unset): add "
                          "--save out.rrd and open that file with `rerun out.rrd` where there is a display")


def _view(args: argparse.Namespace) -> int:
    from ink.config import ConfigError
    from replay.view import view

    if not args.play_seconds > 0:
        raise ConfigError(f"--play-seconds: must be > 0 seconds, got {args.play_seconds}")
    _outputs(("--save", args.save))
    if not args.save and not args.connect:
        _display_or_exit()
    view(args.trace, save=args.save, connect=args.connect, play_seconds=args.play_seconds)
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from replay.reproduce import reproduce

    _outputs(("--trace-out", args.trace_out))
    report = reproduce(args.trace, trace_out=args.trace_out)
    for line in report.warnings:
        print(line, file=sys.stderr)
    print(report.text())
    return 0 if report.identical else 1


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="python -m replay", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    s = sub.add_parser("summary", help="channels, message counts, episodes")
    s.add_argument("trace")
    c = sub.add_parser("compare", help="offline re-evaluation of planners on recorded runs")
    c.add_argument("traces", nargs="+", help="trace files, globs, or directories (a Hydra multirun directory)")
    c.add_argument("--planners", nargs="+", help="candidates (default: the recorded planners)")
    c.add_argument("--modes", nargs="+", default=list(("open_loop", "closed_loop")), choices=["open_loop", "closed_loop"])
    c.add_argument("--set", action="append", default=[], metavar="PLANNER.KEY=VALUE",
                   help="an option of one candidate, e.g. bwts.iterations=20000 (repeatable)")
    c.add_argument("--lowlevel", action="store_true",
                   help="closed loop on continuous traces in the real env with the run's low level (samples)")
    c.add_argument("--time-limit", type=float, default=600.0, metavar="SECONDS",
                   help="a candidate taking longer on one trace and mode gets a FAILED row (default 600; 0: none)")
    c.add_argument("--out", help="the rows as JSON (one per trace, goal, planner and mode; fields: docs/replay.md)")
    c.add_argument("--plot", help="a PNG, one panel per metric (agreement, steps, samples, bumps) with 95%% intervals")
    c.add_argument("--view", action="store_true", help="show the candidates' closed-loop paths in rerun")
    c.add_argument("--save", help="write the --view to this .rrd instead of opening the viewer (implies --view)")
    v = sub.add_parser("view", help="the rerun view of a trace")
    v.add_argument("trace")
    v.add_argument("--save", help="write the recording to this .rrd instead of opening the viewer")
    v.add_argument("--connect", action="store_true", help="send to a running viewer instead of spawning one")
    v.add_argument("--play-seconds", type=float, default=5.0,
                   help="how long the step timeline takes to play the whole run (default 5)")
    r = sub.add_parser("reproduce", help="re-execute a run from its trace and compare the message streams")
    r.add_argument("trace")
    r.add_argument("--trace-out", help="also write the new run's trace here")
    return ap


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] not in COMMANDS and not argv[0].startswith("-"):
        argv = ["summary", *argv]  # `python -m replay TRACE` is the summary
    args = parser().parse_args(argv)
    handlers = {"summary": _summary, "compare": _compare, "view": _view, "reproduce": _reproduce}
    try:
        return handlers[args.command](args)
    except (TraceError, *USER_ERRORS) as exc:
        print(f"error: {user_error(exc) if not isinstance(exc, TraceError) else exc}", file=sys.stderr)
        return 2


def cli() -> None:
    import signal

    signal.signal(signal.SIGPIPE, signal.SIG_DFL)  # `python -m replay t.mcap | head` ends quietly
    try:
        sys.exit(main())
    except KeyboardInterrupt:  # Ctrl-C: replay only reads traces
        print("interrupted by SIGINT: the traces are unchanged; an --out or --save file may be missing or partial",
              file=sys.stderr)
        sys.exit(130)


if __name__ == "__main__":
    cli()
