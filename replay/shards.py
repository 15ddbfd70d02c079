"""Per-trace work over a corpus of traces, spread three ways (``replay compare``, ``reproduce`` and
``summary`` all go through :func:`each`):

- in this process, one trace after the other (``--jobs 1``, the default);
- on ``--jobs N`` processes of this machine (:mod:`concurrent.futures`; each worker imports InK
  once and takes one trace at a time);
- as the jobs of one Hydra multirun through a launcher (``--launcher joblib|ray|submitit_slurm``
  with ``--launcher-set KEY=VALUE``): the engines ``python -m ink.run -m`` and ``ink.bench``'s
  sweeps use, no engine of InK's own. The traces are cut into shards of ``--shard-size`` traces
  (default: 32 jobs, at most 100 traces each); job
  *k* runs ``python -m replay.shards spec=SPEC shard=k``, which does shard *k*'s traces and
  writes their results next to the spec (``shard-K.json``); the parent reads them back. The
  traces and that directory must be on a file system every worker sees (a cluster's shared one).

A task is a module-level function ``task(item, **common) -> dict`` named ``module:function``: the
item says which trace (a dict with its ``path``), ``common`` the options every trace shares, and
the result is plain JSON (rows, a report), so that all three ways give the same results, in the
items' order. Memory stays bounded: a worker holds one trace at a time and the parent only the
results.
"""

from __future__ import annotations

import importlib
import itertools
import json
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterator

#: the most traces a launcher job takes by default, and the fewest jobs a corpus is cut into
#: (docs/replay.md, "At corpus scale": a job's start-up, a few seconds, stays a few percent of its
#: work, and a small corpus still spreads over every worker)
SHARD_SIZE, MIN_SHARDS = 100, 32


def no_results(missing: list[int], code: int, logs: Path) -> str:
    """The line for launcher jobs that wrote no results: the first ten of them, ``...`` if there are more."""
    more = " ..." if len(missing) > 10 else ""
    return f"the launcher's jobs {', '.join(map(str, missing[:10]))}{more} wrote no results (exit {code}; their logs: {logs})"


def default_work_dir() -> Path:
    """Where a launcher's spec, shard results and multirun go without ``--work-dir``:
    ``logs/replay/DATE_TIME-PID`` (one per command)."""
    return Path("logs") / "replay" / f"{time.strftime('%Y-%m-%d_%H-%M-%S')}-{os.getpid()}"


def shard_size(n: int) -> int:
    """The default traces per launcher job for ``n`` traces: ``n / 32`` rounded up, at most 100."""
    return max(1, min(SHARD_SIZE, -(-n // MIN_SHARDS)))


@dataclass(frozen=True)
class Spread:
    """How a command spreads its traces: ``jobs`` local processes, or a Hydra ``launcher``."""

    jobs: int = 1
    launcher: str | None = None
    launcher_set: tuple[str, ...] = ()
    shard_size: int | None = None  # traces per launcher job; None: :func:`shard_size`
    work_dir: Path | None = None  # the launcher's spec, shard results and multirun (default: logs/replay/...)
    progress: bool = True

    def check(self) -> None:
        """Bad values, and a launcher whose plugin is not installed: one line each (a ConfigError), before any work."""
        from ink.config import ConfigError

        if self.jobs < 1:
            raise ConfigError(f"--jobs: must be at least 1, got {self.jobs}")
        if self.shard_size is not None and self.shard_size < 1:
            raise ConfigError(f"--shard-size: must be at least 1, got {self.shard_size}")
        if self.launcher is not None:
            if self.jobs != 1:
                raise ConfigError("--jobs and --launcher: give one (the launcher's own options set its workers, "
                                  "e.g. --launcher-set hydra.launcher.n_jobs=8)")
            from ink.compose import launcher_error

            problem = launcher_error([f"hydra/launcher={self.launcher}", *self.launcher_set])
            if problem:
                raise ConfigError(problem)


def task_function(name: str) -> Callable[..., dict]:
    module, _, fn = name.partition(":")
    return getattr(importlib.import_module(module), fn)


def each(task: str, items: list[dict], common: dict[str, Any], spread: Spread, desc: str) -> Iterator[dict]:
    """``task(item, **common)`` for every item, spread as ``spread`` says: the results one by one, in
    the items' order (a caller that keeps what it needs of each holds no more than that)."""
    if not items:
        return
    if spread.launcher is not None:
        yield from _on_launcher(task, items, common, spread, desc)
        return
    bar = _bar(len(items), desc, spread.progress)
    try:
        if spread.jobs == 1 or len(items) == 1:
            fn = task_function(task)
            for item in items:
                yield fn(item, **common)
                bar.update(1)
        else:
            for res in _on_processes(task, items, common, spread.jobs):
                yield res
                bar.update(1)
    finally:
        bar.close()


def _bar(total: int, desc: str, show: bool) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="trace", leave=False, disable=not show)


def _worker_start(parent: int) -> None:
    """Each local worker: the parent's terminal keeps Ctrl-C (the parent stops the pool), and the
    worker ends within a second of the parent (killed, or gone without stopping the pool: a worker
    of the forkserver is not the parent's child, and would wait for work forever)."""
    import signal
    import threading

    signal.signal(signal.SIGINT, signal.SIG_IGN)

    def alive() -> bool:
        try:
            os.kill(parent, 0)
        except (ProcessLookupError, PermissionError):  # gone (PermissionError: the pid is someone else's now)
            return False
        try:  # a killed parent not yet reaped is a zombie: gone too
            return Path(f"/proc/{parent}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
        except (OSError, IndexError):  # no /proc (macOS): the signal test alone
            return True

    def watch() -> None:
        while alive():
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="parent-watch").start()


def _quiet_broken_pipes() -> None:
    """The pool is being stopped: its queue's feeder thread may still write to the pipe of workers
    that are gone. Under ``SIGPIPE``'s default (the CLIs' setting, for ``| head``) that write kills
    the parent before it reports; ignored, it is an ``EPIPE`` the stopping pool swallows."""
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGPIPE, signal.SIG_IGN)


def _on_processes(task: str, items: list[dict], common: dict[str, Any], jobs: int) -> Iterator[dict]:
    """The results in the items' order, with at most ``4 * jobs`` items in flight: the parent holds
    those, and the results that came back before an earlier item's."""
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    # forkserver where there is one: workers start from a clean process (no inherited threads or
    # open files), InK imported once per worker; spawn elsewhere
    method = "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"
    ctx = mp.get_context(method)
    if method == "forkserver":
        ctx.set_forkserver_preload([task.partition(":")[0]])
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_worker_start, initargs=(os.getpid(),))
    try:
        pending: dict[Any, int] = {}
        done: dict[int, dict] = {}
        queued, following = iter(enumerate(items)), 0
        for i, item in itertools.islice(queued, 4 * jobs):
            pending[pool.submit(_call, task, item, common)] = i
        while pending or done:
            while following in done:
                yield done.pop(following)
                following += 1
            if not pending:
                continue
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                done[pending.pop(fut)] = fut.result()
                for i, item in itertools.islice(queued, 1):
                    pending[pool.submit(_call, task, item, common)] = i
    except BaseException:  # Ctrl-C, SIGTERM, a task's error: stop now, not after the items in flight
        _quiet_broken_pipes()
        stop = getattr(pool, "terminate_workers", None)  # Python 3.14 (it shuts the pool down too)
        if stop is not None:
            stop()
        else:  # before it: the pool's own processes, taken before shutdown forgets them
            workers = list((getattr(pool, "_processes", None) or {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            for proc in workers:
                proc.terminate()
        raise
    pool.shutdown()


def _call(task: str, item: dict, common: dict[str, Any]) -> dict:
    return task_function(task)(item, **common)


def _on_launcher(task: str, items: list[dict], common: dict[str, Any], spread: Spread, desc: str) -> Iterator[dict]:
    import subprocess

    from ink.compose import command, list_sweep

    where = spread.work_dir or default_work_dir()
    where = where.resolve()
    where.mkdir(parents=True, exist_ok=True)
    size = spread.shard_size or shard_size(len(items))
    shards = [items[i:i + size] for i in range(0, len(items), size)]
    spec = where / "spec.json"
    from ink.plugins import ALLOW_ENV

    # the module paths this command's user allowed, for jobs on machines that do not get its environment
    spec.write_text(json.dumps({"task": task, "common": common, "shards": shards,
                                "allow": [a for a in os.environ.get(ALLOW_ENV, "").split(",") if a]}))
    for k in range(len(shards)):
        (where / f"shard-{k}.json").unlink(missing_ok=True)
    cmd = list_sweep("replay.shards", [[f"shard={k}"] for k in range(len(shards))], where / "jobs.json", spread.launcher,
                     spread.launcher_set, where / "multirun", f"spec={spec}")
    print(f"{desc}: {len(items)} traces in {len(shards)} jobs of up to {size} through "
          f"hydra/launcher={spread.launcher} ({where})", file=sys.stderr, flush=True)
    print("  " + command(cmd[3:], "python -m replay.shards"), file=sys.stderr, flush=True)
    code = subprocess.run(cmd, stdout=sys.stderr).returncode  # the launcher's own lines go to stderr: stdout is the report
    missing = [k for k in range(len(shards)) if not (where / f"shard-{k}.json").is_file()]
    if missing:
        from ink.config import ConfigError

        raise ConfigError(no_results(missing, code, where / "multirun"))
    for k in range(len(shards)):  # one shard's results in memory at a time
        yield from json.loads((where / f"shard-{k}.json").read_text())


# -- a launcher's job ---------------------------------------------------------------------------


@dataclass
class ShardJob:
    """``python -m replay.shards spec=SPEC shard=K``: one launcher job (run by :func:`each`)."""

    spec: str = "???"  # the spec.json the parent wrote: task, common options, shards of items
    shard: int = 0


def _job(cfg: Any) -> None:
    spec_path = Path(cfg.spec)
    spec = json.loads(spec_path.read_text())
    from ink.plugins import guard

    guard(spec.get("allow", []))  # a replay job reads traces: only the module paths its user allowed
    fn = task_function(spec["task"])
    results = [fn(item, **spec["common"]) for item in spec["shards"][int(cfg.shard)]]
    done = spec_path.with_name(f"shard-{int(cfg.shard)}.json")
    part = done.with_suffix(".part")
    part.write_text(json.dumps(results))
    part.replace(done)  # whole or absent: a job killed mid-write leaves no half file


def main() -> None:
    import hydra
    from hydra.core.config_store import ConfigStore

    from ink.config import CONF_DIR

    ConfigStore.instance().store(name="replay_shard", node=ShardJob)
    # InK's conf/ on the job's search path: the tasks compose InK's configs inside this Hydra app
    hydra.main(version_base=None, config_path=str(CONF_DIR), config_name="replay_shard")(_job)()


if __name__ == "__main__":
    main()


__all__ = ["MIN_SHARDS", "SHARD_SIZE", "ShardJob", "Spread", "each", "shard_size", "task_function"]
