"""A signal to a sweep's parent stops the sweep (no job starts after it, the running jobs record
``interrupted``), the parent exits 128 + the signal naming the traces, and a parent killed outright
leaves no worker behind (ink/sweep.py). Each test stops the sweep once both first jobs run (their
``.ink-job`` marks are there), so no test waits on a clock."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ink import sweep
from ink.loop import outcome as O
from ink.record import INTERRUPTED_META
from ink.trace import read_trace

ROOT = Path(__file__).resolve().parents[1]
# four jobs that each run far longer than the test waits (they are stopped): two run, two wait
JOBS = ["seed=0,1,2,3", "env=pointenv", "env.layout=hard", "goals=5000"]
RAY_ENV = {"RAY_USAGE_STATS_ENABLED": "0", "RAY_ENABLE_UV_RUN_RUNTIME_ENV": "0"}


def _start(tmp_path: Path, launcher: list[str], env: dict[str, str] | None = None) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, "-m", "ink.run", "-m", *launcher, *JOBS, f"logs_dir={tmp_path}"],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, **(env or {})}, start_new_session=True)


def _wait_running(tmp_path: Path, n: int, proc: subprocess.Popen[str], limit: float = 240) -> list[Path]:
    """The job directories once ``n`` jobs are running (each has written a first goal)."""
    deadline = time.monotonic() + limit
    while time.monotonic() < deadline:
        marks = sorted(tmp_path.glob(f"multirun/*/*/*/{sweep.RUNNING}"))
        if len(marks) >= n and all((m.parent / "trace.mcap").exists() for m in marks):
            return [m.parent for m in marks]
        assert proc.poll() is None, proc.communicate()[1][-3000:]
        time.sleep(0.2)
    proc.kill()
    raise AssertionError(f"{n} jobs never ran: {proc.communicate()[1][-3000:]}")


def _interrupted(trace: Path) -> bool:
    """The trace says the run was interrupted: its last goal, or (a signal while the run was built,
    before its first goal) its metadata record."""
    t = read_trace(trace)
    episodes = t.on("/episode")
    return not t.truncated and (episodes[-1].outcome == "interrupted" if episodes else INTERRUPTED_META in t.metadata)


def _stopped_sweep(tmp_path: Path, launcher: list[str], running: int, signum: int, env=None):
    proc = _start(tmp_path, launcher, env)
    _wait_running(tmp_path, running, proc)
    os.kill(proc.pid, signum)
    out, err = proc.communicate(timeout=120)
    return proc.returncode, out, err


def _ends(tmp_path: Path, sweep_dir: Path | None = None) -> list[sweep.JobEnd]:
    if sweep_dir is None:
        (sweep_dir,) = tmp_path.glob("multirun/*/*")
    return [e for e in (sweep.read_end(d) for d in sweep.job_dirs(sweep_dir)) if e is not None]


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_signalled_joblib_sweep_stops_dispatching_and_names_its_traces(tmp_path, signum):
    code, _, err = _stopped_sweep(tmp_path, ["hydra/launcher=joblib", "hydra.launcher.n_jobs=2"], 2, signum)
    assert code == O.signal_exit(signum), err[-3000:]
    assert "Traceback" not in err
    ends = _ends(tmp_path)
    assert sorted(e.ran for e in ends) == [False, False, True, True]  # the two waiting jobs never began
    ran = [e for e in ends if e.ran]
    assert all(e.exit == O.signal_exit(signum) for e in ran)
    for e in ran:  # forwarded: each running job closed its trace with the goal it was on 'interrupted'
        assert e.trace and _interrupted(Path(e.trace))
        assert e.trace in err  # the parent names it
    assert "2 job(s) ran, 2 not started" in err
    assert len(list(tmp_path.glob("multirun/*/*/*/trace.mcap"))) == 2


def test_a_sweep_signalled_before_its_workers_began_runs_no_job(tmp_path):
    """The workers start after the signal, in processes that never got it: the stop the parent
    wrote in the sweep directory keeps them from running."""
    proc = _start(tmp_path, ["hydra/launcher=joblib", "hydra.launcher.n_jobs=2"])
    deadline = time.monotonic() + 120
    while not list(tmp_path.glob("multirun/*/*")) and time.monotonic() < deadline:  # the launcher made it
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143 and "Traceback" not in err, err[-3000:]
    ends = _ends(tmp_path)
    assert all(not e.ran or (e.trace is None or _interrupted(Path(e.trace))) for e in ends)
    assert not any(e.ran and e.exit == 0 for e in ends)


def test_a_new_sweep_into_a_stopped_sweeps_directory_runs(tmp_path):
    sweep_dir = tmp_path / "again"
    sweep.stop(sweep_dir, signal.SIGTERM)  # what an interrupted sweep into it left
    res = subprocess.run([sys.executable, "-m", "ink.run", "-m", "seed=0,1", "env.world=v:4:2", f"logs_dir={tmp_path}",
                          f"hydra.sweep.dir={sweep_dir}"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr[-2000:]
    assert [e.ran for e in _ends(tmp_path, sweep_dir)] == [True, True]


def test_a_signalled_sweep_on_the_basic_launcher_runs_no_further_job(tmp_path):
    code, _, err = _stopped_sweep(tmp_path, [], 1, signal.SIGTERM)
    assert code == 143 and "Traceback" not in err
    assert "1 job(s) ran, 3 not started" in err and "before the run began" not in err
    (ran,) = [e for e in _ends(tmp_path) if e.ran]
    assert _interrupted(Path(ran.trace))


def test_a_signalled_ray_sweep_stops_as_joblib_does(tmp_path):
    pytest.importorskip("hydra_plugins.hydra_ray_launcher")
    code, _, err = _stopped_sweep(tmp_path, ["hydra/launcher=ray", "+hydra.launcher.ray.init.num_cpus=2"], 2,
                                  signal.SIGTERM, RAY_ENV)
    assert code == 143, err[-3000:]  # Ray's own handlers made it 134 (an abort) or 15
    ran = [e for e in _ends(tmp_path) if e.ran]
    assert len(ran) == 2 and all(_interrupted(Path(e.trace)) for e in ran)


def _tree(root: int) -> set[int]:
    """``root``'s descendants, from ``ps`` (not ink.sweep's own table)."""
    rows = [line.split() for line in subprocess.run(["ps", "-A", "-o", "pid=", "-o", "ppid="], capture_output=True,
                                                     text=True, check=True).stdout.splitlines()]
    children: dict[int, list[int]] = {}
    for pid, ppid in rows:
        children.setdefault(int(ppid), []).append(int(pid))
    out, todo = set(), [root]
    while todo:
        for c in children.get(todo.pop(), []):
            out.add(c)
            todo.append(c)
    return out


def _alive(pids: set[int]) -> set[int]:
    listed = {int(p) for p in subprocess.run(["ps", "-A", "-o", "pid="], capture_output=True, text=True).stdout.split()}
    return pids & listed


def test_no_worker_outlives_a_killed_joblib_parent(tmp_path):
    proc = _start(tmp_path, ["hydra/launcher=joblib", "hydra.launcher.n_jobs=6"])  # two of its six workers idle
    _wait_running(tmp_path, 4, proc)
    workers = _tree(proc.pid)
    assert len(workers) >= 7  # the workers, loky's resource trackers, the watcher
    proc.kill()
    proc.wait()
    deadline = time.monotonic() + sweep.GRACE + 5
    while _alive(workers) and time.monotonic() < deadline:
        time.sleep(0.2)
    left = _alive(workers)
    for pid in left:  # (not to leave them to the next test)
        os.kill(pid, signal.SIGKILL)
    assert not left, f"{len(left)} of the parent's {len(workers)} processes outlived it by {sweep.GRACE + 5} s"
    traces = sorted(tmp_path.glob("multirun/*/*/*/trace.mcap"))
    assert len(traces) == 4 and all(_interrupted(t) for t in traces)  # SIGTERM, then closed


def test_stop_forwards_only_to_the_running_jobs_of_this_host(tmp_path):
    sleepers = [subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"]) for _ in range(2)]
    try:
        for i, (p, host) in enumerate(zip(sleepers, [os.uname().nodename, "elsewhere"])):
            (tmp_path / str(i)).mkdir()
            (tmp_path / str(i) / sweep.RUNNING).write_text(f"{host} {p.pid}\n")
        (tmp_path / "2").mkdir()  # a finished job: no mark
        assert sweep.stop(tmp_path, signal.SIGTERM) == [sleepers[0].pid]
        assert sleepers[0].wait(10) == -signal.SIGTERM and sleepers[1].poll() is None
        assert sweep.stopped_by(tmp_path) == signal.SIGTERM
        sweep.stop(tmp_path, signal.SIGINT)  # a second signal: the first one's record stays
        assert sweep.stopped_by(tmp_path) == signal.SIGTERM
    finally:
        for p in sleepers:
            p.kill()


def test_job_dirs_are_in_the_launchers_order(tmp_path):
    for name in ["10", "2", "0", "1", ".hydra", "notes"]:
        (tmp_path / name).mkdir()
    assert [d.name for d in sweep.job_dirs(tmp_path)] == ["0", "1", "2", "10", "notes"]
    sweep.record_end(tmp_path / "2", sweep.JobEnd("seed=2", 143, None, ran=False))
    assert json.loads((tmp_path / "2" / sweep.EXIT).read_text()) == {"job": "seed=2", "exit": 143, "trace": None, "ran": False}
