"""``python -m replay``: read, re-plan, view and reproduce InK traces, one or a corpus of them.

    python -m replay logs/run.mcap                                   a summary (also: summary TRACE)
    python -m replay logs/multirun/DAY/TIME-PID                      a sweep at a glance: a line per trace, totals
    python -m replay compare TRACE... --planners dstar astar bwts    offline re-evaluation (open and closed loop)
    python -m replay report ROWS.json...                             the report of saved --out rows (shards merged)
    python -m replay view logs/run.mcap [--save out.rrd]             the rerun view
    python -m replay reproduce TRACE...                              re-execute and compare the message streams
    python -m replay repair TRACE...                                 a complete, indexed copy of a killed trace
    python -m replay export TRACE... --minari ink/antmaze-u-v0       the runs as a Minari dataset (re-executed)

TRACE: trace files, globs or directories (every *.mcap below). compare, reproduce and summary take
--jobs N (processes on this machine) or --launcher joblib|ray|submitit_slurm (--launcher-set
KEY=VALUE: the launcher's options) for a corpus: the same results, on more cores (docs/replay.md).
compare and reproduce first print one line per package whose installed version differs from the
one the trace recorded. Exit status: 0; 1 when reproduce diverged or a compare candidate failed (its
rows say FAILED, the other candidates' rows, table and --out stand) or a trace of a corpus could not
be read or re-run; 2 bad input (a file, a flag); 6 an output could not be written (a full disk: the file is absent, not partial).
"""

from __future__ import annotations

import argparse
import sys

from ink.compose import USER_ERRORS, user_error
from ink.loop.outcome import EXIT_TRACE
from ink.output import OutputError
from ink.plugins import guard
from ink.trace import TraceError

COMMANDS = ("summary", "compare", "report", "view", "reproduce", "repair", "export")


def _spread(args: argparse.Namespace):
    """The --jobs / --launcher options as a :class:`replay.shards.Spread`, checked before any work."""
    from pathlib import Path

    from replay.shards import Spread

    spread = Spread(args.jobs, args.launcher, tuple(args.launcher_set), args.shard_size,
                    Path(args.work_dir) if args.work_dir else None)
    spread.check()
    return spread


def _metadata(paths: list) -> list[dict]:
    """Every trace's head metadata (config, versions): a clear error on a file that is no InK trace,
    before any work; a bar where there are many."""
    from tqdm import tqdm

    from ink.trace import read_metadata

    return [read_metadata(p) for p in tqdm(paths, desc="reading the traces' configs", unit="trace", leave=False,
                                            disable=len(paths) < 200)]


def _summary(args: argparse.Namespace) -> int:
    from ink.trace import read_trace
    from ink.trace.checks import check_trace, literal_config
    from replay.rebuild import trace_names, trace_paths
    from replay.shards import each
    from replay.summary import corpus_summary, summarize

    spread = _spread(args)
    paths = trace_paths(args.traces)
    if len(paths) == 1:
        trace = read_trace(paths[0])
        check_trace(trace)
        if trace.warning:
            print(trace.warning, file=sys.stderr)
        try:  # the summary does not use the config; the commands that do refuse it: say so here too
            if not trace.metadata_damaged and "config" in trace.metadata:
                literal_config(trace.metadata["config"].get("yaml", ""), str(paths[0]))
        except TraceError as exc:
            print(f"warning: {exc}", file=sys.stderr)
        print(summarize(trace, str(paths[0])))
        return 0
    rows = list(each("replay.summary:summary_task", [{"path": str(p)} for p in paths], {}, spread, "replay summary"))
    print(corpus_summary(rows, trace_names([str(p) for p in paths])))
    return 1 if any("error" in r for r in rows) else 0


def _compare(args: argparse.Namespace) -> int:
    from ink.versions import change_lines
    from replay import compare as C
    from replay import report as R
    from replay.rebuild import load, recorded_config, trace_paths

    _outputs(("--out", args.out), ("--plot", args.plot), ("--save", args.save))
    args.view = args.view or bool(args.save)  # --save is where the view goes
    if args.view and not args.save:
        _display_or_exit()
    spread = _spread(args)
    paths = trace_paths(args.traces)
    metas = _metadata(paths)  # a file that is not an InK trace: exit 2, before any work
    flats = [C.flat_config(recorded_config(p, m)[0]) for p, m in zip(paths, metas)]  # plain dicts: a few kB a trace
    planners = args.planners or sorted({str(f["planner.name"]) for f in flats})
    overrides = C.candidate_overrides(args.set, planners)  # unknown names, keys and values: exit 2, before any work
    for line in change_lines({str(p): m.get("versions", {}) for p, m in zip(paths, metas)}):
        print(line, file=sys.stderr)
    del metas
    modes = [m for m in C.MODES if m in args.modes]
    got = C.compare_paths([str(p) for p in paths], planners, overrides, flats, modes, args.lowlevel, args.time_limit,
                          args.view, spread)
    if len(paths) == 1 and got.unreadable:  # the one trace could not be compared: its line, as the other commands say it
        raise TraceError(got.unreadable[0])
    for line in got.warnings:
        print(line, file=sys.stderr)
    for line in got.unreadable:
        print(f"error: {line}", file=sys.stderr)
    failed = R.print_report(got.rows, args.out, args.plot)
    if args.view:
        from replay.view import compare_view

        readable = [p for p in paths if str(p) in got.paths]
        compare_view([load(p) for p in readable], got.paths, save=args.save)
    return 1 if failed or got.unreadable else 0


def _report(args: argparse.Namespace) -> int:
    from replay import report as R

    _outputs(("--out", args.out), ("--plot", args.plot))
    rows, warnings = R.read_rows(args.rows)
    for line in warnings:
        print(line, file=sys.stderr)
    return 1 if R.print_report(rows, args.out, args.plot) else 0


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
    from ink.config import ConfigError
    from replay.rebuild import trace_paths
    from replay.reproduce import corpus_lines, reproduce
    from replay.shards import each

    _outputs(("--trace-out", args.trace_out))
    spread = _spread(args)
    paths = trace_paths(args.traces)
    if len(paths) == 1 and spread.launcher is None:
        report = reproduce(paths[0], trace_out=args.trace_out)
        for line in report.warnings:
            print(line, file=sys.stderr)
        print(report.text())
        return 0 if report.identical else 1
    if args.trace_out:
        raise ConfigError(f"--trace-out: one trace only ({len(paths)} given); it is where that trace's re-run is written")
    _metadata(paths)  # a file that is not an InK trace: exit 2, before any work
    results = list(each("replay.reproduce:reproduce_task", [{"path": str(p)} for p in paths], {}, spread, "replay reproduce"))
    for r in results:
        for line in r.get("report", {}).get("warnings", []):
            print(line, file=sys.stderr)
    lines, ok = corpus_lines(results)
    print("\n".join(lines))
    return 0 if ok else 1


def _repair(args: argparse.Namespace) -> int:
    from ink.config import ConfigError
    from replay.rebuild import trace_paths
    from replay.repair import repair

    paths = trace_paths(args.traces)
    if args.out and len(paths) > 1:
        raise ConfigError(f"--out: one trace only ({len(paths)} given); without it each copy goes beside its trace as NAME.repaired.mcap")
    _outputs(("--out", args.out))
    for p in paths:
        try:
            print(repair(p, args.out).text())
        except ValueError as exc:
            raise ConfigError(str(exc)) from None
    return 0


def _export(args: argparse.Namespace) -> int:
    from ink.config import ConfigError
    from replay.export import Diverged, ExportError, check_new, export
    from replay.rebuild import trace_paths

    paths = trace_paths(args.traces)
    try:
        check_new(args.minari)  # before any work
        _metadata(paths)  # a file that is not an InK trace: exit 2, before any work
        done = export(paths, args.minari, args.level, allow_damaged=args.allow_damaged)
    except Diverged as exc:  # not bad input: the recording and this install disagree (exit 1, as reproduce)
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except ExportError as exc:
        raise ConfigError(str(exc)) from None
    print(done.text())
    return 0


def _add_allow(p: argparse.ArgumentParser) -> None:
    p.add_argument("--allow-module", action="append", default=[], metavar="MODULE:ATTR",
                   help="import this planner module path where a trace records it (planner=MODULE:ATTR of a quick-path "
                        "run); without it replay imports nothing a trace names (docs/security.md)")


def _add_spread(p: argparse.ArgumentParser) -> None:
    from replay.shards import MIN_SHARDS, SHARD_SIZE

    g = p.add_argument_group("over a corpus (docs/replay.md, 'At corpus scale')")
    g.add_argument("--jobs", type=int, default=1, metavar="N", help="processes on this machine, one trace at a time each (default 1)")
    g.add_argument("--launcher", help="the jobs of one Hydra multirun through this launcher instead: joblib, ray, "
                                      "submitit_slurm (its extra installed; the traces on a file system every worker sees)")
    g.add_argument("--launcher-set", action="append", default=[], metavar="KEY=VALUE",
                   help="a launcher override, e.g. hydra.launcher.n_jobs=8 or +hydra.launcher.ray.init.address=HOST:6379")
    g.add_argument("--shard-size", type=int, default=None, metavar="N",
                   help=f"traces per launcher job (default: {MIN_SHARDS} jobs, at most {SHARD_SIZE} traces each)")
    g.add_argument("--work-dir", help="where a launcher's spec, shard results and job logs go (default logs/replay/TIME-PID)")


def parser() -> argparse.ArgumentParser:
    from ink.bench import seconds

    ap = argparse.ArgumentParser(prog="python -m replay", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    s = sub.add_parser("summary", help="channels, message counts, episodes; over a corpus, a line per trace and totals")
    s.add_argument("traces", nargs="+", help="trace files, globs, or directories (a Hydra multirun directory)")
    _add_spread(s)
    c = sub.add_parser("compare", help="offline re-evaluation of planners on recorded runs")
    c.add_argument("traces", nargs="+", help="trace files, globs, or directories (a Hydra multirun directory)")
    c.add_argument("--planners", nargs="+", help="candidates (default: the recorded planners)")
    c.add_argument("--modes", nargs="+", default=list(("open_loop", "closed_loop")), choices=["open_loop", "closed_loop"])
    c.add_argument("--set", action="append", default=[], metavar="PLANNER.KEY=VALUE",
                   help="an option of one candidate, e.g. bwts.iterations=20000 (repeatable)")
    c.add_argument("--lowlevel", action="store_true",
                   help="closed loop on continuous traces in the real env with the run's low level (samples)")
    c.add_argument("--time-limit", type=seconds, default=600.0, metavar="SECONDS",
                   help="a candidate taking longer on one trace and mode gets a FAILED row (default 600; 0: none)")
    c.add_argument("--out", help="the rows as JSON (one per trace, goal, planner and mode; fields: docs/replay.md)")
    c.add_argument("--plot", help="a PNG, one panel per metric (agreement, steps, samples, bumps) with 95%% intervals")
    c.add_argument("--view", action="store_true", help="show the candidates' closed-loop paths in rerun")
    c.add_argument("--save", help="write the --view to this .rrd instead of opening the viewer (implies --view)")
    _add_spread(c)
    _add_allow(c)
    rp = sub.add_parser("report", help="the report (table, paired lines, plot) of saved --out rows, several shards merged")
    rp.add_argument("rows", nargs="+", help="--out files of `python -m replay compare`")
    rp.add_argument("--out", help="all the rows as one JSON file")
    rp.add_argument("--plot", help="a PNG, one panel per metric with 95%% intervals")
    v = sub.add_parser("view", help="the rerun view of a trace")
    v.add_argument("trace")
    v.add_argument("--save", help="write the recording to this .rrd instead of opening the viewer")
    v.add_argument("--connect", action="store_true", help="send to a running viewer instead of spawning one")
    v.add_argument("--play-seconds", type=float, default=5.0,
                   help="how long the step timeline takes to play the whole run (default 5)")
    _add_allow(v)
    r = sub.add_parser("reproduce", help="re-execute a run from its trace and compare the message streams")
    r.add_argument("traces", nargs="+", help="trace files, globs, or directories (a Hydra multirun directory)")
    r.add_argument("--trace-out", help="also write the new run's trace here (one trace only)")
    _add_allow(r)
    _add_spread(r)
    rep = sub.add_parser("repair", help="write a complete, indexed copy of a killed or corrupt trace (what every reader opens)")
    rep.add_argument("traces", nargs="+", help="trace files, globs, or directories")
    rep.add_argument("--out", help="where the copy goes (one trace only; default: NAME.repaired.mcap beside it)")
    ex = sub.add_parser("export", help="the runs of traces as a Minari dataset, re-executed from the traces (docs/replay.md)")
    ex.add_argument("traces", nargs="+", help="trace files, globs, or directories (point env, PointMaze, AntMaze)")
    ex.add_argument("--minari", required=True, metavar="DATASET_ID", help="the Minari dataset id, e.g. ink/antmaze-u-v0 "
                    "(written under MINARI_DATASETS_PATH, default ~/.minari/datasets)")
    ex.add_argument("--level", choices=["goal", "subgoal"], default="goal",
                    help="an episode is one InK goal (default), or one subgoal's execution")
    ex.add_argument("--allow-damaged", action="store_true",
                    help="export a cut or corrupt trace's finished goals too (said in the dataset's provenance); "
                         "without it a damaged trace is refused")
    _add_allow(ex)
    return ap


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] not in COMMANDS and not argv[0].startswith("-"):
        argv = ["summary", *argv]  # `python -m replay TRACE` is the summary
    args = parser().parse_args(argv)
    # a trace is data: no module path it names is imported, only those typed here (docs/security.md)
    guard([*(getattr(args, "planners", None) or []), *(getattr(args, "allow_module", None) or [])])
    handlers = {"summary": _summary, "compare": _compare, "report": _report, "view": _view, "reproduce": _reproduce,
                "repair": _repair, "export": _export}
    try:
        return handlers[args.command](args)
    except OutputError as exc:  # a full disk, an I/O error: the file is absent, not partial
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_TRACE
    except (TraceError, *USER_ERRORS) as exc:
        print(f"error: {user_error(exc) if not isinstance(exc, TraceError) else exc}", file=sys.stderr)
        return 2


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the main thread is, so that a pool of workers is stopped as on Ctrl-C."""


def cli() -> None:
    import signal

    def terminate(_signum: int, _frame: object) -> None:
        raise _Terminated

    signal.signal(signal.SIGPIPE, signal.SIG_DFL)  # `python -m replay t.mcap | head` ends quietly
    signal.signal(signal.SIGTERM, terminate)
    try:
        sys.exit(main())
    except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM: replay only reads traces
        name, code = ("SIGTERM", 143) if isinstance(exc, _Terminated) else ("SIGINT", 130)
        print(f"interrupted by {name}: the traces are unchanged; an --out or --save file may be missing or partial",
              file=sys.stderr)
        sys.exit(code)


if __name__ == "__main__":
    cli()
