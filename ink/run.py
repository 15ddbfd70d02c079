"""``python -m ink.run``: one InK run, recorded as an MCAP trace (``--help`` for usage).

    python -m ink.run                          # D* on the default grid world
    python -m ink.run planner=astar env.world=v:4:2
    python -m ink.run -m planner=dstar,bwts seed=0,1   # a sweep: one trace per job; a failed job is reported

Only the command line: the run is built by :mod:`ink.build` and recorded by :mod:`ink.record`
from the composed config. The trace goes to the Hydra run directory and is copied to
``logs/run.mcap`` (the latest run), also when the run fails, raises, or is stopped by Ctrl-C or
SIGTERM (both leave a complete, indexed file whose last ``/episode`` says ``interrupted``). The
exit status is documented in :mod:`ink.loop.outcome`.
"""

from __future__ import annotations

import os
import signal
import sys


def _not_begun(signum: int) -> str:
    return f"interrupted by {signal.Signals(signum).name} before the run began: no trace written"


def _before_start(signum: int, _frame: object = None) -> None:
    """Ctrl-C or SIGTERM before a run opened its trace: one line, no traceback, 128 + the signal."""
    print(_not_begun(signum), file=sys.stderr)
    sys.exit(128 + signum)


def _while_importing(signum: int, _frame: object) -> None:
    """Ctrl-C or SIGTERM while Python imports: nothing is made yet, so the process ends here, at
    once (an exception raised inside an import can come out as another: hydra's import turned it
    into a ModuleNotFoundError with a traceback)."""
    os.write(2, (_not_begun(signum) + "\n").encode())
    os._exit(128 + signum)


if __name__ == "__main__":  # while Python still imports (a second or so)
    signal.signal(signal.SIGINT, _while_importing)
    signal.signal(signal.SIGTERM, _while_importing)

import json
import logging
import shutil
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig

from ink.compose import (SWEEP_FLAGS, USER_ERRORS, config_error, flags_first, launcher_error, logs_dir_of,
                         override_value, pinned_sweep_dir, split_args, user_error)
from ink import sweep
from ink.loop import outcome as O
from ink.planners.base import PlannerError
from ink.record import held_up_to, logs_dir_problem, publish, record, summary
from ink.trace import EpisodeMsg, TraceWriteError


def discard_run_dir(out_dir: Path, trace_path: Path) -> None:
    """Remove the trace of a run that never began (a usage error) and its Hydra run directory, if
    nothing else is in it (a sweep's job directory keeps its ``exit.json``)."""
    trace_path.unlink(missing_ok=True)
    if HydraConfig.get().mode == RunMode.MULTIRUN:
        return
    if all(p.name == ".hydra" or p.suffix == ".log" and p.stat().st_size == 0 for p in out_dir.iterdir()):
        shutil.rmtree(out_dir, ignore_errors=True)
        try:
            out_dir.parent.rmdir()  # the day's directory, if this was its only run
        except OSError:
            pass


#: Hydra's launchers that print the sweep directory themselves ("sweep output dir : DIR"); for the
#: others (the basic one, submitit) ink.run prints it
ANNOUNCING_LAUNCHERS = ("joblib", "ray")
#: Hydra's launchers whose jobs run in worker processes on this machine (a watcher ends them if the
#: parent is killed, :mod:`ink.sweep`)
WORKER_LAUNCHERS = ("joblib", "ray")

_STARTED = False  # a job began: an interrupt from here on is after Hydra composed the run's config


def job(cfg: DictConfig) -> int:
    """One run; returns its exit status. User errors print one or two lines; a bug re-raises
    (its traceback is shown) after the trace has recorded it as ``error``. Ctrl-C and SIGTERM raise
    where the run is (noted, not raised, while Hydra composed it and while the trace is published).
    A trace that cannot be written (a full disk) stops the run at the first failed write."""
    global _STARTED
    _STARTED = True
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    trace_path = out_dir / str(cfg.trace_name)
    ends: list[EpisodeMsg] = []  # the goals' end records, for the reason a goal was not reached

    def goal_ends(msg: object) -> None:
        if isinstance(msg, EpisodeMsg) and msg.outcome != O.Outcome.RUNNING:
            ends.append(msg)

    publishing = True
    with O.raising_interrupts():
        try:
            O.raise_pending()  # one noted while Hydra composed this job's config
            run, results = record(cfg, trace_path, goal_ends)
            info = summary(run, results)
            print(f"{cfg.planner.name} on {cfg.env.name}: {info}")
            for end in ends:
                if end.outcome in (O.Outcome.NO_PATH, O.Outcome.ERROR) and end.message:
                    print(f"goal {end.goal_index}: {end.outcome}: {end.message}", file=sys.stderr)
            (out_dir / "result.json").write_text(json.dumps(info))
            return O.run_exit_code([r.outcome for r in results])
        except TraceWriteError as exc:
            logging.raiseExceptions = False  # Hydra's log file is on the same disk: its errors are not news
            step = held_up_to(trace_path)
            held = f"the trace holds the run up to step {step}" if step is not None else "the trace holds nothing readable"
            print(f"error: {exc.reason} writing {trace_path}: the run stopped; {held}", file=sys.stderr)
            return O.EXIT_TRACE
        except PlannerError as exc:  # a plug-in broke the interface: its name and what it did, no traceback into InK
            print(f"error: {exc} (the trace records the goal as 'error')", file=sys.stderr)
            return O.EXIT_ERROR
        except USER_ERRORS as exc:
            if getattr(exc, "before_run", False):  # nothing ran: no trace, no empty run directory
                discard_run_dir(out_dir, trace_path)
                publishing = False
                print(f"error: {user_error(exc)} (no trace written)", file=sys.stderr)
            else:  # e.g. a search past its budget: the trace records the goal as 'error' with this message
                print(f"error: {user_error(exc)} (the trace records the goal as 'error')", file=sys.stderr)
            return O.EXIT_USAGE
        except KeyboardInterrupt as exc:  # O.Interrupted (Ctrl-C or SIGTERM), or a KeyboardInterrupt of Python's
            signum = getattr(exc, "signum", signal.SIGINT)
            if not trace_path.exists():
                discard_run_dir(out_dir, trace_path)
                print(_not_begun(signum), file=sys.stderr)
            else:
                print(f"interrupted by {signal.Signals(signum).name}", file=sys.stderr)
            return O.signal_exit(signum)
        finally:
            with O.deferred_interrupts():  # logs/run.mcap is refreshed whole; a signal now stops what follows
                if publishing and trace_path.exists():
                    _publish(cfg, trace_path)


def _publish(cfg: DictConfig, trace_path: Path) -> None:
    """``logs/run.mcap`` (and with ``rrd=true`` the view, beside the trace and as ``logs/run.rrd``)."""
    logs_dir = Path(str(cfg.logs_dir))
    try:
        latest = publish(trace_path, logs_dir)
    except OSError as exc:
        print(f"trace: {trace_path} ({logs_dir / 'run.mcap'} not refreshed: {exc.strerror or exc})", file=sys.stderr)
        return
    print(f"trace: {trace_path} (latest: {latest})")
    if cfg.get("rrd"):
        from replay.view import view

        rrd = trace_path.with_suffix(".rrd")  # each job's own: a sweep keeps every job's view
        view(str(trace_path), save=str(rrd))
        publish(rrd, logs_dir, "run.rrd")


@hydra.main(version_base=None, config_path="../conf", config_name="config")
def _main(cfg: DictConfig) -> None:
    if HydraConfig.get().mode != RunMode.MULTIRUN:
        code = job(cfg)
        if code:
            sys.exit(code)
        return
    hc = HydraConfig.get()
    name = hc.job.override_dirname or "defaults"
    job_dir = Path(hc.runtime.output_dir)
    # marked running before it looks for the parent's stop: the parent writes the stop, then signals
    # the jobs marked, so a job is either signalled or sees the stop (noted, not raised, until job())
    with O.deferred_interrupts(), sweep.running(job_dir):
        signum = O.pending() or sweep.stopped_by(Path(hc.sweep.dir))
        if signum:  # the sweep was stopped before this job began: it does not run (the parent says so once)
            sweep.record_end(job_dir, sweep.JobEnd(name, O.signal_exit(signum), None, ran=False))
            return
        try:  # a sweep goes on past a failed job
            code = job(cfg)
        except Exception as exc:  # a bug in one job: reported, recorded in its trace, the sweep goes on
            print(f"job {name}: {type(exc).__name__}: {exc}", file=sys.stderr)
            code = O.EXIT_ERROR
    # every launcher (local, joblib, Ray, Slurm) leaves this beside the job's trace; the sweep's
    # summary reads them back
    trace = job_dir / str(cfg.trace_name)
    sweep.record_end(job_dir, sweep.JobEnd(name, code, str(trace) if trace.exists() else None))


def main() -> None:
    """Entry point: config errors exit 2 with one line (Hydra's own, for a wrong type or an
    unknown key, included); a sweep exits 1 if any job did not reach every goal. Ctrl-C and SIGTERM
    exit 128 + the signal with one line, whenever they come."""
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)  # `python -m ink.run | head` ends quietly
    try:
        with O.deferred_interrupts():  # while configs compose; job() raises them where the run is
            _cli()
        O.raise_pending()  # one that came after the last job, while Hydra finished
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", signal.SIGINT)
        if not _STARTED:
            _before_start(signum)
        print(f"interrupted by {signal.Signals(signum).name} after the run ended "
              "(its trace is complete and published)", file=sys.stderr)
        sys.exit(O.signal_exit(signum))
    finally:  # the process exits with the run's status: a signal while Python shuts down changes nothing
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)


def _cli() -> None:
    from ink.config import register

    register()  # the schemas and the planner plug-ins, before Hydra composes (its --help too)
    args = flags_first(sys.argv[1:])
    problem = config_error(args)
    is_sweep = bool(set(SWEEP_FLAGS) & set(args))
    overrides = split_args(args)[1]
    if not problem and is_sweep:
        problem = launcher_error(overrides)
    if not problem:
        problem = logs_dir_problem(logs_dir_of(overrides))
        if problem:
            print(f"error: {problem}", file=sys.stderr)
            sys.exit(O.EXIT_TRACE if "disk full" in problem else O.EXIT_USAGE)
    O.raise_pending()  # Ctrl-C while the overrides were checked: before Hydra makes a run directory
    if problem:
        print(f"error: {problem}\n(no trace written; `python -m ink.run --help` lists the config groups and keys)", file=sys.stderr)
        sys.exit(O.EXIT_USAGE)
    sweep_dir = None
    if is_sweep:  # one directory for every job, whichever process or machine runs it
        sweep_dir = Path(pinned_sweep_dir(overrides))
        args = [a for a in args if not a.startswith("hydra.sweep.dir=")] + [f"hydra.sweep.dir={override_value(str(sweep_dir))}"]
        launcher = next((o.split("=", 1)[1] for o in reversed(overrides) if o.lstrip("+").startswith("hydra/launcher=")), "basic")
        if launcher not in ANNOUNCING_LAUNCHERS:  # the directory, once, whichever launcher runs the jobs
            print(f"sweep output dir : {sweep_dir}", flush=True)
    sys.argv[1:] = args
    if sweep_dir is None:
        _hydra_main()
        return
    # a signal to a sweep's parent stops the sweep: no job starts after it, the running ones get it
    sweep.clear(sweep_dir)  # a stop left by an earlier sweep into the same directory
    watcher = sweep.watch() if launcher in WORKER_LAUNCHERS else None  # ends the workers if this process is killed
    if launcher == "ray":
        from hydra_plugins.ink_ray_signals import keep_handlers_through_ray

        keep_handlers_through_ray()
    try:
        with O.deferred_interrupts(then=lambda signum: sweep.stop(sweep_dir, signum)):
            _hydra_main()
    finally:
        if watcher is not None:
            sweep.release(watcher)
    signum = O.pending()
    if signum:
        print(sweep.summary(sweep_dir, signum), file=sys.stderr)
        sys.exit(O.signal_exit(signum))
    failed = sweep.failures(sweep_dir)
    if failed:
        print(f"sweep {sweep_dir}: {len(failed)} job(s) did not reach every goal: {', '.join(failed)}", file=sys.stderr)
        sys.exit(O.EXIT_ERROR)


def _hydra_main() -> None:
    try:
        _main()
    except SystemExit as exc:
        if exc.code == 1 and not _STARTED:
            O.raise_pending()  # Hydra's composition, cut short by a signal, said it failed
            sys.exit(O.EXIT_USAGE)
        raise

if __name__ == "__main__":
    main()
