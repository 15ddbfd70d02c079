"""The recorder never loses or mislabels a run: concurrent runs, cuts, interrupts, bad input."""

from __future__ import annotations

import functools
import itertools
import json
import subprocess
import sys
from pathlib import Path

import pytest

from ink.trace import read_trace

ROOT = Path(__file__).resolve().parent.parent


def test_runs_started_together_get_their_own_directories_and_traces(tmp_path):
    # a shell loop or a Slurm array starts runs in the same second
    procs = [subprocess.Popen([sys.executable, "-m", "ink.run", "env=pointenv", "env.layout=hard", "goals=60",
                               "lowlevel=scripted", f"seed={s}", f"logs_dir={tmp_path}"], cwd=ROOT,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for s in (0, 1, 2)]
    outs = [p.communicate(timeout=180) for p in procs]
    assert [p.returncode for p in procs] == [0, 0, 0], outs
    dirs = sorted(p.parent for p in (tmp_path / "runs").rglob("trace.mcap"))
    assert len(dirs) == 3 and len({d.name for d in dirs}) == 3
    seeds = set()
    for d in dirs:
        trace = read_trace(d / "trace.mcap")
        assert not trace.truncated and len([m for m in trace.on("/episode") if m.outcome == "reached"]) == 60
        assert json.loads((d / "result.json").read_text())["goals_reached"] == 60
        assert (d / ".hydra" / "overrides.yaml").is_file()
        seeds.add(next(ln for ln in trace.metadata["config"]["yaml"].splitlines() if ln.startswith("seed:")))
    assert seeds == {"seed: 0", "seed: 1", "seed: 2"}
    latest = read_trace(tmp_path / "run.mcap")  # one complete trace of one of them
    assert not latest.truncated and (tmp_path / "run.mcap").read_bytes() in [(d / "trace.mcap").read_bytes() for d in dirs]


def test_compare_on_a_cut_trace_leaves_the_unfinished_goal_out_and_says_so(half_cut_trace, tmp_path):
    cut = half_cut_trace
    out = tmp_path / "rows.json"
    res = subprocess.run([sys.executable, "-m", "replay", "compare", str(cut), "--planners", "dstar", "--out", str(out)],
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    warning = [ln for ln in res.stderr.splitlines() if "left out of the rows" in ln]
    assert len(warning) == 1 and "(cut off)" in warning[0]
    assert sum("is truncated" in ln for ln in res.stderr.splitlines()) == 1
    rows = json.loads(out.read_text())
    recorded = [r for r in rows if r["mode"] == "recorded"]
    closed = [r for r in rows if r["mode"] == "closed_loop"]
    finished = [m for m in read_trace(cut).on("/episode") if m.outcome != "running"]
    assert 0 < len(recorded) == len(finished) < 20 and len(closed) == len(recorded)
    # the recorded planner reproduces itself on every goal that finished
    assert [r["steps"] for r in recorded] == [r["steps"] for r in closed]


def test_an_interrupt_while_the_run_is_built_leaves_its_own_trace_saying_so(tmp_path):
    import signal
    import time

    (tmp_path / "run.mcap").write_bytes(b"an older, unrelated run")
    proc = subprocess.Popen([sys.executable, "-m", "ink.run", "planner=bwts", "env=antmaze", f"logs_dir={tmp_path}"],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while time.time() < deadline and not list((tmp_path / "runs").rglob("trace.mcap")):
        time.sleep(0.02)
    proc.send_signal(signal.SIGTERM)  # the trace has just opened: the ant's env and policy are being built
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 143 and "Traceback" not in err, (out, err)
    trace = read_trace(tmp_path / "run.mcap")  # refreshed: this run's trace, not the older one
    assert "name: antmaze" in trace.metadata["config"]["yaml"]
    episodes = trace.on("/episode")
    assert trace.metadata.get("interrupted", {}).get("signal") == "SIGTERM" or episodes[-1].outcome == "interrupted"
    summary = subprocess.run([sys.executable, "-m", "replay", str(tmp_path / "run.mcap")], cwd=ROOT,
                             capture_output=True, text=True, timeout=60)
    assert summary.returncode == 0 and "interrupted" in summary.stdout


def test_an_interrupt_during_start_up_is_one_line(tmp_path):
    import signal
    import time

    for signum, code in ((signal.SIGINT, 130), (signal.SIGTERM, 143)):
        proc = subprocess.Popen([sys.executable, "-m", "ink.run", f"logs_dir={tmp_path}"], cwd=ROOT,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(0.3)  # Python is importing
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=60)
        if proc.returncode == 0:  # the machine was quicker than the signal: nothing to check this time
            continue
        assert proc.returncode == code and "Traceback" not in err and len(err.strip().splitlines()) <= 2, err
        assert "interrupted by" in err


# `python -m ink.run` with a signal sent to itself at one point of its life; a library that gets the
# interrupt's exception turns it into another (OmegaConf did, mid-composition: an AttributeError
# that Hydra then reported as a config error, exit 2)
_SIGNAL_AT = """
import os, runpy, signal, sys
import hydra._internal.config_loader_impl as loader
import ink.record

when, signum = sys.argv[1], getattr(signal, sys.argv[2])
calls = []

def send():
    try:
        os.kill(os.getpid(), signum)
        sum(range(10000))  # the handler runs here
    except KeyboardInterrupt:
        raise RuntimeError("an interrupt's exception, lost inside a library") from None

load = loader.ConfigLoaderImpl.load_configuration
def loading(self, *args, **kwargs):
    calls.append(1)
    if when == f"compose{len(calls)}":
        send()
    return load(self, *args, **kwargs)
loader.ConfigLoaderImpl.load_configuration = loading

publish = ink.record.publish
def publishing(*args):
    latest = publish(*args)
    if when == "published":
        send()
    return latest
ink.record.publish = publishing

sys.argv = ["ink.run", *sys.argv[3:]]
runpy.run_module("ink.run", run_name="__main__", alter_sys=True)
"""


@pytest.mark.parametrize("when", ["compose1", "compose2", "compose3", "published"])
def test_an_interrupt_at_any_point_is_honoured_and_tells_the_truth(tmp_path, when):
    # compose1: while ink.run checks the overrides; compose2/3: while Hydra composes the job's config;
    # published: just after logs/run.mcap was refreshed with the (complete, reached) run
    import signal

    before = signal.getsignal(signal.SIGINT)  # default_int_handler, or SIG_IGN in a pytest-xdist worker
    (tmp_path / "run.mcap").write_bytes(b"an older, unrelated run")
    for name, code in (("SIGINT", 130), ("SIGTERM", 143)):
        res = subprocess.run([sys.executable, "-c", _SIGNAL_AT, when, name, f"logs_dir={tmp_path}"], cwd=ROOT,
                             capture_output=True, text=True, timeout=120)
        err = res.stderr.strip()
        assert res.returncode == code and "Traceback" not in err and len(err.splitlines()) == 1, (when, name, err)
        assert err.startswith(f"interrupted by {name}"), err
        if when == "published":
            assert "after the run ended" in err
            episodes = read_trace(tmp_path / "run.mcap").on("/episode")
            assert episodes[-1].outcome == "reached"
        else:
            assert "before the run began: no trace written" in err
            assert (tmp_path / "run.mcap").read_bytes() == b"an older, unrelated run"
            assert not list(tmp_path.rglob("trace.mcap")) and not list(tmp_path.rglob(".hydra"))
    assert signal.getsignal(signal.SIGINT) is before  # (this process: untouched)


def test_a_usage_error_says_no_trace_was_written_and_leaves_no_run_directory(tmp_path):
    res = subprocess.run([sys.executable, "-m", "ink.run", "env=pointenv", "lowlevel.checkpoint=nope",
                          f"logs_dir={tmp_path}"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and "(no trace written)" in res.stderr and "Traceback" not in res.stderr
    assert not list(tmp_path.rglob("trace.mcap")) and not list(tmp_path.rglob(".hydra"))


def test_random_goals_are_drawn_from_the_cells_the_start_can_reach(tmp_path):
    # a 6x6 grid with a walled-off free pocket at its top-right corner
    rows = ["....#.", "....##", "......", "......", "......", "......"]
    (tmp_path / "pocket.txt").write_text("\n".join(rows) + "\n")
    res = subprocess.run([sys.executable, "-m", "ink.run", f"env.map_file={tmp_path / 'pocket.txt'}", "env.goal=[5,0]",
                          "goals=200", f"logs_dir={tmp_path}"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    goals = {tuple(m.goal) for m in read_trace(tmp_path / "run.mcap").on("/episode")}
    assert (5, 5) not in goals and len(goals) > 20  # the pocket (row 0 of the file is y = 5) never drawn


def test_a_lone_hash_inside_a_comment_block_is_a_comment():
    from ink.envs.layouts import parse_layout

    layout = parse_layout("# a maze\n#\n# more words\n..#\n...\n")
    assert layout.walls.shape == (2, 3) and layout.walls[1, 2] and not layout.walls[0].any()
    one_column = parse_layout("#\n.\n")  # no comment before it: a row
    assert one_column.walls.shape == (2, 1) and one_column.walls[1, 0]


def test_training_refuses_to_resume_with_other_settings(tmp_path):
    def train(*overrides: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "ink.train", "env=pointenv", "train.total_steps=200",
                               "train.eval_episodes=2", "train.final_eval_episodes=2", f"logs_dir={tmp_path}", *overrides], cwd=ROOT,
                              capture_output=True, text=True, timeout=300)

    assert train().returncode == 0
    before = (tmp_path / "train" / "pointenv" / "pointenv.json").read_text()
    res = train("train.net=[32]")
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert "train.net: [64, 64] -> [32]" in res.stderr and "resume=false" in res.stderr
    meta = json.loads((tmp_path / "train" / "pointenv" / "pointenv.json").read_text())
    assert meta["train"]["net"] == [64, 64]  # the weights' metadata still tells the truth
    res = train("train.algo=ppo")  # before: a PPO training replaced the SAC one
    assert res.returncode == 2 and "train.algo: 'sac' -> 'ppo'" in res.stderr and "Traceback" not in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1, res.stderr
    assert (tmp_path / "train" / "pointenv" / "pointenv.json").read_text() == before
    fresh = train("train.net=[32]", "resume=false")
    assert fresh.returncode == 0, fresh.stderr
    assert json.loads((tmp_path / "train" / "pointenv" / "pointenv.json").read_text())["train"]["net"] == [32]


def test_train_and_sweep_config_errors_are_one_line_and_exit_2(tmp_path):
    for cmd, message in ((["ink.train", "env=nope"], "Could not find 'env/nope'"),
                         (["ink.train", "train.total_steps=abc"], "could not be converted to Integer"),
                         (["ink.train", "train.foo=1"], "train.foo: not an option of TrainConfig"),
                         (["ink.run", "-m", "planner=dstar,nope"], "Could not find 'planner/nope'")):
        res = subprocess.run([sys.executable, "-m", *cmd, f"logs_dir={tmp_path}"], cwd=ROOT, capture_output=True,
                             text=True, timeout=120)
        assert res.returncode == 2 and message in res.stderr and len(res.stderr.strip().splitlines()) == 2, (cmd, res.stderr)


def test_help_lists_every_option_of_each_config_group():
    res = subprocess.run([sys.executable, "-m", "ink.run", "--help"], cwd=ROOT, capture_output=True, text=True,
                         timeout=60)
    listed = {ln.split(":")[0]: ln.split(":")[1].split("(")[0] for ln in res.stdout.splitlines()
              if ln.split(":")[0] in ("planner", "env", "lowlevel") and "," in ln}
    from ink.plugins import registered, registered_envs

    plugged = {"planner": set(registered()), "env": set(registered_envs()), "lowlevel": set()}  # (env: ogbench has no yaml)
    for group, line in listed.items():
        options = {p.stem for p in (ROOT / "conf" / group).glob("*.yaml")} | plugged[group]
        assert {o.strip() for o in line.split(",")} == options, group
    assert {"planner", "env", "lowlevel"} == set(listed) and "sorb" in listed["planner"]


def test_the_printed_summary_gives_totals_and_names_first_and_last_goal(tmp_path):
    res = subprocess.run([sys.executable, "-m", "ink.run", "env=pointenv", "env.layout=hard", "goals=30",
                          "lowlevel=scripted", f"logs_dir={tmp_path}"], cwd=ROOT, capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, res.stderr
    result = json.loads(next((tmp_path / "runs").rglob("result.json")).read_text())
    ends = [m for m in read_trace(tmp_path / "run.mcap").on("/episode") if m.outcome != "running"]
    assert len(ends) == 30
    assert result["steps"] == sum(m.steps for m in ends) and result["samples"] == sum(m.samples for m in ends)
    assert (result["first_goal_steps"], result["first_goal_samples"]) == (ends[0].steps, ends[0].samples)
    assert (result["last_goal_steps"], result["last_goal_samples"]) == (ends[-1].steps, ends[-1].samples)
    assert f"'steps': {result['steps']}" in res.stdout and "'outcome': 'reached'" in res.stdout  # plain words, not an enum's repr


def test_empty_benches_and_unwritable_outputs_are_refused_before_any_run(tmp_path):
    def bench(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "ink.bench", *args], cwd=ROOT, capture_output=True, text=True,
                              timeout=120)

    for args, message in ((["symbolic", "--planner", "bwts", "--worlds", "h", "--seeds", "0", "--out", str(tmp_path / "f.json")],
                           "--seeds: must be >= 1"),
                          (["continuous", "--pairs", "0"], "--pairs: must be >= 1"),
                          (["antmaze", "--seeds", "0"], "--seeds: must be >= 1"),
                          (["symbolic", "--goal", "99", "99"], "--goal 99 99: outside the 10x10 grid"),
                          (["symbolic", "--out", "/dev/null/rows.json"], "/dev/null is not a directory"),
                          # the U's ends are 6 moves apart around its inner wall: no pair is 7 apart
                          (["antmaze", "--classes", "--large", "u", "--min-distance", "7"],
                           "no two free cells of u are that far apart along the maze (the farthest are 6 cells apart)"),
                          (["continuous", "--env", "pointmaze", "--layouts", "u", "--min-distance", "7"],
                           "(the farthest are 6 cells apart)")):
        res = bench(*args)
        assert res.returncode == 2 and message in res.stderr and "Traceback" not in res.stderr, (args, res.stderr)
        assert len(res.stderr.strip().splitlines()) <= 2, res.stderr
    assert not (tmp_path / "f.json").exists()
    out = tmp_path / "new" / "dir" / "rows.json"  # a missing directory is made before the runs
    res = bench("symbolic", "--planner", "dstar", "--worlds", "h", "--out", str(out))
    assert res.returncode == 0 and json.loads(out.read_text())[0]["planner"] == "dstar"


def test_broken_or_mismatched_checkpoints_are_one_line_errors(tmp_path):
    shipped = ROOT / "ink" / "lowlevel" / "checkpoints"
    (tmp_path / "garbage.pt").write_bytes(bytes(range(256)) * 4)
    (tmp_path / "empty.pt").write_bytes(b"")
    for name in ("garbage", "empty"):
        (tmp_path / f"{name}.json").write_text((shipped / "pointenv.json").read_text())
    (tmp_path / "x.txt").write_text("not a checkpoint")
    cases = [(["env=pointenv", f"lowlevel.checkpoint={tmp_path / 'garbage.pt'}"], "garbage.pt is not a readable weights-only"),
             (["env=pointenv", f"lowlevel.checkpoint={tmp_path / 'empty.pt'}"], "empty.pt is not a readable weights-only"),
             (["env=pointenv", "lowlevel.checkpoint=pointmaze"], "was trained on env=pointmaze (observations of 4 values)"),
             (["env=pointmaze", "lowlevel.checkpoint=antmaze"], "was trained on env=antmaze (observations of 29 values)"),
             (["env=pointenv", f"lowlevel.checkpoint={tmp_path / 'x.txt'}"], "x.txt is not a checkpoint"),
             (["env=pointenv", "lowlevel=ant"], "lowlevel=ant is the ant's (env=antmaze)")]
    for overrides, message in cases:
        res = subprocess.run([sys.executable, "-m", "ink.run", *overrides, f"logs_dir={tmp_path / 'logs'}"], cwd=ROOT,
                             capture_output=True, text=True, timeout=120)
        assert res.returncode == 2 and message in res.stderr, (overrides, res.stderr)
        assert "Traceback" not in res.stderr and len(res.stderr.strip().splitlines()) == 1, res.stderr


def random_prior(path: Path, n: int, seed: int = 0) -> Path:
    """A prior file of n random 10x10 worlds, 15% walls, each with a path from (0, 0) to (9, 9)."""
    import numpy as np

    from ink.core.search import UNREACHABLE, distance_field

    rng, worlds = np.random.default_rng(seed), []
    while len(worlds) < n:
        walls = rng.random((10, 10)) < 0.15
        walls[0, 0] = walls[9, 9] = False
        if distance_field(walls, (9, 9))[0, 0] < UNREACHABLE:
            worlds.append("\n".join("".join("#" if c else "." for c in row) for row in walls[::-1]))
    path.write_text("\n---\n".join(worlds) + "\n")
    return path


def test_the_exact_solver_past_its_budgets_is_a_clear_error_and_a_truthful_trace(tmp_path):
    import time

    prior = random_prior(tmp_path / "p300.txt", 300)
    for overrides, message in ((["planner.belief=hv", "planner.node_budget=100"], "budget of 100 nodes"),
                               ([f"planner.belief={prior}", "planner.seconds_budget=2"], "budget of 2 s")):
        t0 = time.monotonic()
        res = subprocess.run([sys.executable, "-m", "ink.run", "planner=exact", "env.world=empty", *overrides,
                              f"logs_dir={tmp_path}"], cwd=ROOT, capture_output=True, text=True, timeout=120)
        assert res.returncode == 2 and message in res.stderr and "Traceback" not in res.stderr, res.stderr
        assert time.monotonic() - t0 < 60
        end = read_trace(tmp_path / "run.mcap").on("/episode")[-1]
        assert end.outcome == "error" and message in end.message


def test_bad_output_locations_are_one_line_errors_before_anything_is_made(tmp_path):
    for overrides, message in ((["trace_name="], "trace_name: must be a plain file name"),
                               (["trace_name=a/b.mcap"], "trace_name: must be a plain file name"),
                               (["logs_dir=/dev/null/x"], "logs_dir: cannot make or write the directory '/dev/null/x'")):
        res = subprocess.run([sys.executable, "-m", "ink.run", *overrides], cwd=tmp_path, capture_output=True,
                             text=True, timeout=120, env={**__import__("os").environ, "PYTHONPATH": str(ROOT)})
        assert res.returncode == 2 and message in res.stderr and "Traceback" not in res.stderr, res.stderr
        assert len(res.stderr.strip().splitlines()) == 2
    assert not list(tmp_path.iterdir())  # no logs/ or run directory was made


@functools.lru_cache(maxsize=1)
def _short_grid_run():
    """The config of :func:`_sent_at`'s run, composed once (a compose costs 0.45 s, a build 5 ms)."""
    from ink.compose import compose

    return compose(["env.world=h:3:5", "goals=3"])


def _sent_at(n: int | None, between: int | None = None, first: bool = False):
    """A short grid run executed with a real SIGTERM sent to this process as its ``n``-th message is
    emitted, once it is in (``first``: before it is: the signal came while the writer waited), or,
    with ``between``, just after goal ``between`` returned: the messages recorded, and the
    interrupt raised (None if the run ended first)."""
    import os
    import signal

    from ink.build import build
    from ink.loop import outcome
    from ink.loop.agent import Agent
    from ink.record import execute

    run = build(_short_grid_run())
    msgs: list = []

    def emit(msg):
        if first and len(msgs) + 1 == n:
            os.kill(os.getpid(), signal.SIGTERM)  # the handler runs at the next bytecode: the message is lost
        msgs.append(msg)
        if not first and len(msgs) == n:
            os.kill(os.getpid(), signal.SIGTERM)  # the handler runs in emit's caller

    real = Agent.run_goal

    def run_goal(self, obs, goal, goal_index=0):
        out = real(self, obs, goal, goal_index)
        if goal_index == between:
            os.kill(os.getpid(), signal.SIGTERM)
        return out

    outcome._pending.clear()
    Agent.run_goal = run_goal
    try:
        with outcome.raising_interrupts():
            try:
                execute(run, emit)
                outcome.raise_pending()  # a signal noted during the last record comes out here
            except KeyboardInterrupt as exc:
                return msgs, exc
    finally:
        Agent.run_goal = real
        outcome._pending.clear()
    return msgs, None


def _episodes_tell_the_truth(msgs, exc) -> None:
    from ink.trace import EpisodeMsg, WorldMsg

    assert exc is not None, "every SIGTERM stops the run"
    episodes = [m for m in msgs if isinstance(m, EpisodeMsg)]
    if not any(isinstance(m, WorldMsg) for m in msgs):
        assert not episodes and getattr(exc, "before_world", False)
        return
    starts, ends = episodes[0::2], episodes[1::2]
    assert len(starts) == len(ends), "every goal that began has its end record"
    assert all(s.outcome == "running" and e.outcome != "running" and s.goal_index == e.goal_index == i
               for i, (s, e) in enumerate(zip(starts, ends)))
    assert [e.outcome for e in ends[:-1]] == ["reached"] * (len(ends) - 1)
    assert ends, "a run stopped after its /world record records the goal it stopped"
    assert ends[-1].outcome == "interrupted" or len(ends) == 3, "the last goal says interrupted (or the run was over)"


def test_a_sigterm_at_any_record_or_between_goals_leaves_every_goal_ended_and_the_last_interrupted():
    total = len(_sent_at(None)[0])
    assert total > 10
    for n, first in itertools.product(range(1, total + 1), (False, True)):
        msgs, exc = _sent_at(n, first=first)
        if n == total:  # the last goal's end record: the run is over, the signal comes out after it
            assert msgs[-1].outcome == "reached" and exc is not None
            continue
        _episodes_tell_the_truth(msgs, exc)
        assert len(msgs) <= n + 3, "the run stops at once (at most the goal's end and the next goal's pair)"
    for goal in (0, 1):
        msgs, exc = _sent_at(None, between=goal)
        _episodes_tell_the_truth(msgs, exc)
        last = msgs[-1]
        assert last.goal_index == goal + 1 and last.outcome == "interrupted" and last.steps == 0
        assert "before the goal began" in last.message
