"""``python -m ink.run``: one InK run, recorded as an MCAP trace (``--help`` for usage).

    python -m ink.run                          # D* on the default grid world
    python -m ink.run planner=astar env.world=v:4:2
    python -m ink.run -m planner=dstar,bwts seed=0,1   # a sweep: one trace per job; a failed job is reported

The run is built by :mod:`ink.build` from the composed config. The trace goes to the Hydra run
directory and is copied to ``logs/run.mcap`` (the latest run), also when the run fails, raises,
or is stopped by Ctrl-C or SIGTERM (both leave a complete, indexed file whose last ``/episode``
says ``interrupted``). The exit status is documented in :mod:`ink.outcome`.
"""

from __future__ import annotations

import signal
import sys

if __name__ == "__main__":  # Ctrl-C or SIGTERM while Python still imports (a second or so): one line, no traceback
    def _before_start(signum: int, _frame: object) -> None:
        print(f"interrupted by {signal.Signals(signum).name} before the run began: no trace written "
              "(logs/run.mcap is still the previous run's)", file=sys.stderr)
        sys.exit(128 + signum)

    signal.signal(signal.SIGINT, _before_start)
    signal.signal(signal.SIGTERM, _before_start)

import hashlib
import json
import os
import shutil
import subprocess
import time
from pathlib import Path
from typing import Any

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf

from ink import outcome as O
from ink.agent import Emit, GoalResult
from ink.build import USER_ERRORS, Run, build, compose, config_error, user_error
from ink.envs.layouts import Layout
from ink.trace.messages import WorldMsg, rows_of



#: the metadata record of a run interrupted before it began (its trace has no /world)
INTERRUPTED_META = "interrupted"


def run_metadata(cfg: DictConfig) -> dict[str, dict[str, str]]:
    """Resolved config, package versions and git commit, for the trace's MCAP metadata."""
    from ink.versions import installed

    versions = installed()
    commit, dirty = "unknown", False
    try:  # one git call: the commit (branch.oid) and whether tracked files changed
        root = Path(__file__).resolve().parent.parent
        st = subprocess.run(["git", "status", "--porcelain=v2", "--branch", "--untracked-files=no"], cwd=root,
                            capture_output=True, text=True, timeout=5)
        if st.returncode == 0:
            lines = st.stdout.splitlines()
            commit = next((ln.split()[2] for ln in lines if ln.startswith("# branch.oid ")), "unknown")
            dirty = any(not ln.startswith("#") for ln in lines)
    except (OSError, subprocess.SubprocessError):
        pass
    return {
        "config": {"yaml": OmegaConf.to_yaml(cfg, resolve=True)},
        "versions": versions,
        "git": {"commit": commit, "dirty": str(dirty)},
    }


def world_message(run: Run) -> WorldMsg:
    """The ``/world`` record: the true maze, its abstraction, start and goal."""
    env, ec = run.env, run.config.env
    if ec.name == "grid":
        name = Path(ec.map_file).stem if ec.map_file else ec.world
        layout = rows_of(env.walls)
        return WorldMsg(0, "grid", name, layout, layout, 1.0, [0.0, 0.0], 1, list(run.start), list(run.goal))
    ab = env.abstraction
    return WorldMsg(0, ec.name, env.layout.name, rows_of(env.layout.walls), rows_of(ab.refine(env.layout.walls)),
                    float(ab.scale), [float(v) for v in ab.origin], int(ab.resolution), list(run.start), list(run.goal))


def execute(run: Run, emit: Emit) -> list[GoalResult]:
    """The goal sequence of a run (stops at the first goal not reached); with ``revisit``, the agent
    then starts again from the first start and reaches the first goal once more, keeping its map."""
    emit(world_message(run))
    agent = run.agent(emit)
    options = {"start": run.start, "goal": run.goal}
    obs, _ = run.env.reset(seed=run.seeds.env, options=options)
    results: list[GoalResult] = []
    for i, g in enumerate(run.goals):
        obs, result = agent.run_goal(obs, g, goal_index=i)
        results.append(result)
        if not result.reached:
            return results
    if run.config.revisit:
        obs, _ = run.env.reset(options=options)
        results.append(agent.run_goal(obs, run.goal, goal_index=len(results))[1])
    return results


def summary(run: Run, results: list[GoalResult]) -> dict[str, Any]:
    """The run in one line: its outcome (the last goal's), goals reached, steps and samples over all
    goals, the first and the last goal's own, and the goals' seconds."""
    first, last = (results[0], results[-1]) if results else (None, None)
    return {"outcome": last.outcome if last else "interrupted", "goals_reached": sum(r.reached for r in results),
            "goals": len(run.goals) + int(run.config.revisit), "steps": sum(r.steps for r in results),
            "samples": sum(r.samples for r in results),
            "first_goal_steps": first.steps if first else 0, "first_goal_samples": first.samples if first else 0,
            "last_goal_steps": last.steps if last else 0, "last_goal_samples": last.samples if last else 0,
            "seconds": round(sum(r.seconds for r in results), 4)}


def record(cfg: DictConfig, trace_path: Path, also: Emit | None = None,
           layout: Layout | None = None) -> tuple[Run, list[GoalResult]]:
    """Build the run (in ``layout`` instead of the config's world, if given) and execute it into a
    trace at ``trace_path`` (closed whatever happens); ``also`` sees every message too."""
    from ink.trace import TraceWriter

    results: list[GoalResult] = []
    # the trace opens first, so an interrupt while the run is built (seconds for the ant) still
    # leaves a trace that says so (metadata ``interrupted``)
    with TraceWriter(trace_path, run_metadata(cfg)) as trace:
        try:
            run = build(cfg, layout)
        except USER_ERRORS as exc:
            exc.before_run = True  # type: ignore[attr-defined]  # nothing ran: job() removes the trace
            raise
        except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM as O.Interrupted
            trace.write_metadata(INTERRUPTED_META, {"signal": str(exc) or "SIGINT", "when": "while the run was built"})
            raise
        if run.checkpoint is not None:
            lowlevel = {"checkpoint": str(run.checkpoint), "sha256": sha256(run.checkpoint)}
            righting = getattr(getattr(run.lowlevel, "controller", None), "righting", None)  # the ant's learned recovery
            if righting is not None:
                lowlevel.update(righting_checkpoint=str(Path(righting.path).resolve()), righting_sha256=sha256(righting.path))
            trace.write_metadata("lowlevel", lowlevel)
        if also is None:
            results = execute(run, trace.emit)
        else:
            def both(msg: Any) -> None:
                trace.emit(msg)
                also(msg)

            results = execute(run, both)
    return run, results


def sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def publish(trace_path: Path, logs_dir: Path) -> Path:
    """Copy the trace to ``logs/run.mcap`` atomically (readers never see half a file; the jobs of a
    parallel sweep each copy to a file of their own first, and the last to finish wins)."""
    logs_dir.mkdir(parents=True, exist_ok=True)
    latest = logs_dir / "run.mcap"
    tmp = logs_dir / f".run.mcap.{os.getpid()}.tmp"
    shutil.copyfile(trace_path, tmp)
    os.replace(tmp, latest)
    return latest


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


def _on_signal(signum: int, _frame: Any) -> None:
    raise O.Interrupted(signum)


_STARTED = False


def job(cfg: DictConfig) -> int:
    """One run; returns its exit status. User errors print one or two lines; a bug re-raises
    (its traceback is shown) after the trace has recorded it as ``error``."""
    global _STARTED
    _STARTED = True
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    trace_path = out_dir / str(cfg.trace_name)
    signal.signal(signal.SIGTERM, _on_signal)
    try:
        run, results = record(cfg, trace_path)
        info = summary(run, results)
        print(f"{cfg.planner.name} on {cfg.env.name}: {info}")
        (out_dir / "result.json").write_text(json.dumps(info))
        return O.run_exit_code([r.outcome for r in results])
    except USER_ERRORS as exc:
        if getattr(exc, "before_run", False):  # nothing ran: no trace, no empty run directory
            discard_run_dir(out_dir, trace_path)
            print(f"error: {user_error(exc)} (no trace written)", file=sys.stderr)
        else:  # e.g. a search past its budget: the trace records the goal as 'error' with this message
            print(f"error: {user_error(exc)} (the trace records the goal as 'error')", file=sys.stderr)
        return O.EXIT_USAGE
    except O.Interrupted as exc:
        print(f"interrupted by {signal.Signals(exc.signum).name}", file=sys.stderr)
        return O.signal_exit(exc.signum)
    except KeyboardInterrupt:
        print("interrupted by SIGINT", file=sys.stderr)
        return O.signal_exit(signal.SIGINT)
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        if trace_path.exists():
            latest = publish(trace_path, Path(str(cfg.logs_dir)))
            print(f"trace: {trace_path} (latest: {latest})")
            if cfg.get("rrd"):
                from replay.view import view

                view(str(latest), save=str(latest.with_suffix(".rrd")))


@hydra.main(version_base=None, config_path="../conf", config_name="config")
def _main(cfg: DictConfig) -> None:
    if HydraConfig.get().mode != RunMode.MULTIRUN:
        code = job(cfg)
        if code:
            sys.exit(code)
        return
    hc = HydraConfig.get()
    name = hc.job.override_dirname or "defaults"
    try:  # a sweep goes on past a failed job
        code = job(cfg)
    except Exception as exc:  # a bug in one job: reported, recorded in its trace, the sweep goes on
        print(f"job {name}: {type(exc).__name__}: {exc}", file=sys.stderr)
        code = O.EXIT_ERROR
    # every launcher (local, joblib, Ray, Slurm) leaves this beside the job's trace; the sweep's
    # summary reads them back
    (Path(hc.runtime.output_dir) / "exit.json").write_text(json.dumps({"job": name, "exit": code}))


def main() -> None:
    """Entry point: config errors exit 2 with one line (Hydra's own, for a wrong type or an
    unknown key, included); a sweep exits 1 if any job did not reach every goal."""
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)  # `python -m ink.run | head` ends quietly
    signal.signal(signal.SIGINT, signal.default_int_handler)  # Ctrl-C raises KeyboardInterrupt where the run is
    signal.signal(signal.SIGTERM, _on_signal)
    try:
        _cli()
    except KeyboardInterrupt as exc:  # Ctrl-C or SIGTERM before a run opened its trace (job() handles the rest)
        name = str(exc) if isinstance(exc, O.Interrupted) else "SIGINT"
        print(f"interrupted by {name} before the run began: no trace written (logs/run.mcap is still the "
              "previous run's)", file=sys.stderr)
        sys.exit(O.signal_exit(getattr(exc, "signum", signal.SIGINT)))


def _cli() -> None:
    problem = config_error(sys.argv[1:])
    if problem:
        print(f"error: {problem}\n(`python -m ink.run --help` lists the config groups and keys)", file=sys.stderr)
        sys.exit(O.EXIT_USAGE)
    started = time.time()
    try:
        _main()
    except SystemExit as exc:
        if exc.code == 1 and not _STARTED:
            sys.exit(O.EXIT_USAGE)
        raise
    if {"-m", "--multirun"} & set(sys.argv[1:]):
        failed = sweep_failures(_logs_dir(sys.argv[1:]), started)
        if failed:
            print(f"sweep: {len(failed)} job(s) did not reach every goal: {', '.join(failed)}", file=sys.stderr)
            sys.exit(O.EXIT_ERROR)


def _logs_dir(overrides: list[str]) -> Path:
    given = [o.split("=", 1)[1] for o in overrides if o.startswith("logs_dir=")]
    return Path(given[-1] if given else str(compose([]).logs_dir))


def sweep_failures(logs_dir: Path, since: float) -> list[str]:
    """Jobs of the sweep started at ``since`` that exited non-zero (from their ``exit.json``)."""
    out = []
    for f in sorted((logs_dir / "multirun").glob("*/*/*/exit.json")):
        if f.stat().st_mtime >= since - 1:
            job = json.loads(f.read_text())
            if job["exit"]:
                out.append(f"{job['job']} (exit {job['exit']})")
    return out


if __name__ == "__main__":
    main()
