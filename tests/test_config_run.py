"""The configuration issue: validated configs, one factory, honest outcomes and exit codes.

Each test reproduces one finding of the issue through the path a user takes (``python -m ink.run``
in a subprocess, or the factory that it calls) and checks the corrected behaviour.
"""

from __future__ import annotations

import inspect
import json
import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ink.build import build, build_planner
from ink.compose import compose, user_error
from ink.config import ConfigError, validate
from ink.core.grid import GridMap
from ink.envs.layouts import LayoutError
from ink.loop import outcome as O
from ink.loop.agent import Agent
from ink.trace import EpisodeMsg, read_trace

ROOT = Path(__file__).resolve().parent.parent


def ink_run(*overrides: str, logs: Path, timeout: float = 120) -> subprocess.CompletedProcess:
    """``python -m ink.run OVERRIDES`` as a user runs it, with its logs in ``logs``."""
    return subprocess.run([sys.executable, "-m", "ink.run", *overrides, f"logs_dir={logs}"], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


# -- one default, in conf/ -------------------------------------------------------------------------


def test_bench_and_run_build_the_same_planner():
    """The symbolic bench without --set uses conf/planner/*.yaml, as ink.run does (not constructor defaults)."""
    from ink.bench.symbolic import run_overrides

    for name, key, attr in (("bwts", "iterations", "iterations"), ("bamcp", "simulations", "simulations")):
        bench_cfg = validate(compose(run_overrides(name, "hv", (0, 0), (9, 9), []) + ["seed=0"]))
        run_cfg = validate(compose([f"planner={name}"]))
        planner = build_planner(bench_cfg.planner, "grid", (10, 10), (0, 0), (9, 9), 0)
        assert getattr(planner, attr) == getattr(run_cfg.planner, key) == getattr(bench_cfg.planner, key)


@pytest.mark.parametrize("cls_path,schema", [
    ("ink.planners.astar:AStarPlanner", "PathPlannerConf"), ("ink.planners.dstar:DStarLite", "PathPlannerConf"),
    ("ink.planners.bwts_planners:BWTSPlanner", "BWTSConf"), ("ink.planners.bwts_planners:InkBWTSPlanner", "BWTSConf"),
    ("ink.planners.bwts_planners:RestartingBWTSPlanner", "BWTSConf"), ("ink.planners.bamcp:BAMCPPlanner", "BAMCPConf"),
    ("ink.planners.exact:ExactPlanner", "ExactConf"), ("ink.planners.fullgraph:FullGraphPlanner", "FullGraphConf"),
    ("ink.loop.sorb:SorbAgent", "SorbConf"), ("ink.lowlevel.ant:AntController", "AntConf"),
])
def test_components_take_their_schema_object_and_default_no_setting(cls_path, schema):
    """A component built from a config group takes that group's schema object and declares no
    default for any of the schema's settings: conf/ holds every value once, Python cannot win."""
    import dataclasses
    import importlib

    from ink import config as C

    module, cls = cls_path.split(":")
    params = inspect.signature(getattr(importlib.import_module(module), cls)).parameters
    annotations = [str(p.annotation) for p in params.values()]
    assert schema in annotations, f"{cls} takes a {schema}"
    settings = {f.name for f in dataclasses.fields(getattr(C, schema))}
    for name, p in params.items():
        assert name not in settings or p.default is inspect.Parameter.empty, f"{cls}({name}=...) defaults a setting"
        assert name in ("emit", "step_cap", "progress") or p.default is inspect.Parameter.empty, \
            f"{cls}({name}={p.default!r}): a default outside conf/"


def test_every_group_option_validates_to_its_schema_object():
    """RunConfig's groups are typed Any for OmegaConf; validate gives each option's schema object."""
    import typing

    from ink import config as C
    from ink.compose import planner_names

    for group, union in (("planner", C.PlannerConf), ("env", C.EnvConf), ("lowlevel", C.LowLevelConf)):
        for yaml in sorted((C.CONF_DIR / group).glob("*.yaml")):
            extra = ["env=antmaze"] if yaml.stem == "ant" else ["env=pointenv"] if group == "lowlevel" else []
            if yaml.stem == "sb3":  # its one mandatory value: the model file (any existing file passes the schema)
                extra.append(f"lowlevel.path={C.CONF_DIR / 'config.yaml'}")
            obj = getattr(validate(compose([*extra, f"{group}={yaml.stem}"])), group)
            assert isinstance(obj, typing.get_args(union)), (group, yaml.stem, type(obj))
    assert planner_names() >= {p.stem for p in (C.CONF_DIR / "planner").glob("*.yaml")}  # and the installed plug-ins


def test_make_planner_takes_conf_values_and_checks_changes():
    from ink.planners import make_planner

    assert make_planner("bamcp").simulations == validate(compose(["planner=bamcp"])).planner.simulations
    assert make_planner("bamcp", simulations=77).simulations == 77
    with pytest.raises(ConfigError, match="planner.iterations"):
        make_planner("bwts", iterations=0)
    with pytest.raises(ConfigError, match="planner.simulations"):
        make_planner("bamcp", simulations=0)
    with pytest.raises(ConfigError, match="Key 'itrations' not in 'BWTSConf'"):
        make_planner("bwts", itrations=5)


# -- clear errors, no tracebacks, exit 2 ----------------------------------------------------------


@pytest.mark.parametrize("overrides,message", [
    (["planner=bwts", "planner.c_e=-5"], "planner.c_e: the LCB exploration constant must be > 0"),
    (["planner=bwts", "planner.backend=cuda"], "planner.backend: use auto"),
    (["goals=-1"], "goals: the number of goals in sequence must be >= 1"),
    (["goals=0"], "goals: the number of goals"),
    (["env=pointenv", "env.noise=-1"], r"env.noise: the action noise std must be in \[0, 1\]"),
    (["env.start=[0]"], r"env.start: expected two integers \[x, y\]"),
    (["planner=bamcp", "planner.prior=1.5"], r"planner.prior: p\(free\) of an unknown cell must be in \(0, 1\]"),
    (["env.world=q:1:1"], "world spec 'q:1:1' not understood"),
    (["env=antmaze", "lowlevel=scripted"], "point envs only"),
    (["env=antmaze", "lowlevel.unstick_steps=-1"], "lowlevel.unstick_steps: need unstick_steps >= 0"),
    (["env=pointenv", "lowlevel.threads=0"], "lowlevel.threads: must be >= 1 thread"),
    (["env=pointenv", "lowlevel.checkpoint=nope"], "python -m ink.train"),
    (["planner=bwts", "planner.belief=w3", "env=pointenv"], "use a maze on the prior.s grid"),
])
def test_bad_values_are_config_errors(overrides, message):
    with pytest.raises(ConfigError, match=message):
        build(compose(overrides))


def test_a_policy_run_infers_on_the_configured_threads_one_by_default():
    import torch

    before = torch.get_num_threads()
    try:
        for overrides, threads in ((["env=pointenv", "lowlevel.threads=2"], 2), (["env=pointenv"], 1),
                                   (["env=antmaze"], 1), (["env=pointenv", "lowlevel.threads=3"], 3)):
            torch.set_num_threads(2 if threads == 1 else 1)
            built = build(compose(overrides))
            assert built.checkpoint is not None and torch.get_num_threads() == threads, overrides
    finally:
        torch.set_num_threads(before)


@pytest.mark.parametrize("overrides,message", [
    (["planner=bwts", "planner.c_e=abc"], "planner.c_e=abc: Value 'abc' of type 'str' could not be converted to Float"),
    (["planner=bamcp", "planner.prior=abc"], "planner.prior=abc"),
    (["step_cap=abc"], "step_cap=abc: Value 'abc' of type 'str' could not be converted to Integer"),
    (["env.start=[0.5,0]"], "Value '0.5' of type 'float' could not be converted to Integer"),
    (["planner=nope"], "Available options in 'planner': astar, bamcp, bwts, dstar, exact"),
    (["env.bogus=1"], "env.bogus: not an option of GridEnvConf"),
])
def test_wrong_types_are_rejected_by_hydra_naming_the_key(overrides, message):
    from ink.compose import USER_ERRORS

    with pytest.raises(USER_ERRORS) as info:
        compose(overrides)
    assert message in user_error(info.value)


def test_layout_file_errors(tmp_path):
    binary = tmp_path / "blob.bin"
    binary.write_bytes(bytes(range(256)))
    with pytest.raises(LayoutError, match="not a text layout file"):
        build(compose([f"env.map_file={binary}"]))


@pytest.mark.parametrize("overrides,message", [
    (["planner=bwts", "planner.c_e=abc"], "planner.c_e=abc"),
    (["planner=bwts", "planner.c_e=-5"], "planner.c_e"),
    (["env.map_file=/bin/sh"], "not a text layout file"),
])
def test_cli_user_errors_are_one_or_two_lines_and_exit_2(tmp_path, overrides, message):
    res = ink_run(*overrides, logs=tmp_path)
    assert res.returncode == O.EXIT_USAGE, res.stderr
    assert message in res.stderr and "Traceback" not in res.stderr + res.stdout
    assert len(res.stderr.strip().splitlines()) <= 2


# -- honest outcomes -------------------------------------------------------------------------------


class Boom:
    """A planner with a bug: its third decision raises."""

    name = "boom"

    def reset(self, knowledge, start, goal):
        self.n = 0

    def decide(self, knowledge, cell):
        from ink.planners.base import Decision

        self.n += 1
        if self.n == 3:
            raise TypeError("unsupported operand type(s) for *: 'float' and 'str'")
        return Decision((cell[0], cell[1] + 1))


def test_an_exception_inside_a_goal_is_recorded_as_error_not_reached():
    run = build(compose([]))
    msgs = []
    agent = Agent(run.env, Boom(), run.lowlevel, GridMap.unknown(run.env.grid_shape), msgs.append)
    obs, _ = run.env.reset()
    with pytest.raises(TypeError):
        agent.run_goal(obs, run.goal)
    end = [m for m in msgs if isinstance(m, EpisodeMsg)][-1]
    assert end.outcome == "error" and "TypeError" in end.message and end.steps == 2


@pytest.mark.parametrize("overrides,code,outcome", [
    (["planner=exact", "env.world=v:4:2"], 3, "no_path"),
    (["step_cap=3"], 4, "step_cap"),
    ([], 0, "reached"),
])
def test_exit_status_tells_failure_from_success(tmp_path, overrides, code, outcome):
    res = ink_run(*overrides, logs=tmp_path)
    assert res.returncode == code == O.EXIT_CODES[outcome], res.stderr
    ends = [m for m in read_trace(tmp_path / "run.mcap").on("/episode") if m.outcome != "running"]
    assert ends[-1].outcome == outcome and (outcome == "reached" or ends[-1].message)


def test_sigterm_leaves_a_complete_trace_that_says_interrupted(tmp_path):
    from mcap.reader import make_reader

    (tmp_path / "run.mcap").write_bytes(b"the previous run")
    proc = subprocess.Popen([sys.executable, "-m", "ink.run", "env=pointenv", "env.layout=hard", "goals=100000",
                             "lowlevel=scripted", f"logs_dir={tmp_path}"], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    traces = tmp_path / "runs"
    deadline = time.time() + 60
    while time.time() < deadline and not any(p.stat().st_size > 50_000 for p in traces.rglob("trace.mcap")):
        time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, err
    with open(tmp_path / "run.mcap", "rb") as f:  # refreshed, and indexed: the summary section is there
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics.message_count > 500  # 50 KB of trace, message indexes included
    trace = read_trace(tmp_path / "run.mcap")
    assert not trace.truncated and trace.on("/episode")[-1].outcome == "interrupted"


def test_a_sweep_reports_a_failed_job_and_goes_on(tmp_path):
    res = subprocess.run([sys.executable, "-m", "ink.run", "-m", "planner=exact,dstar", "env.world=v:4:2",
                          f"logs_dir={tmp_path}"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode == O.EXIT_ERROR
    assert "1 job(s) did not reach every goal" in res.stderr and "exit 3" in res.stderr
    results = sorted(tmp_path.glob("multirun/*/*/*/result.json"))
    assert [json.loads(p.read_text())["outcome"] for p in results] == ["no_path", "reached"]


def test_a_joblib_sweep_runs_jobs_in_parallel_and_reports_the_failed_one(tmp_path):
    res = subprocess.run([sys.executable, "-m", "ink.run", "-m", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2",
                          "planner=exact,dstar", "env.world=v:4:2", f"logs_dir={tmp_path}"], cwd=ROOT,
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == O.EXIT_ERROR and "exit 3" in res.stderr, res.stderr[-2000:]
    assert "1 job(s) did not reach every goal" in res.stderr  # the other job is fine (both publish logs/run.mcap)
    assert len(list(tmp_path.glob("multirun/*/*/*/trace.mcap"))) == 2


def test_a_local_ray_sweep_runs_both_jobs_and_reports_the_failed_one(tmp_path):
    pytest.importorskip("hydra_plugins.hydra_ray_launcher")
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0", "RAY_ENABLE_UV_RUN_RUNTIME_ENV": "0"}
    res = subprocess.run([sys.executable, "-m", "ink.run", "-m", "hydra/launcher=ray",
                          "+hydra.launcher.ray.init.num_cpus=2", "planner=exact,dstar", "env.world=v:4:2",
                          f"logs_dir={tmp_path}"], cwd=ROOT, capture_output=True, text=True, timeout=300, env=env)
    assert res.returncode == O.EXIT_ERROR and "exit 3" in res.stderr, res.stderr[-2000:]
    results = sorted(tmp_path.glob("multirun/*/*/*/result.json"))
    assert sorted(json.loads(p.read_text())["outcome"] for p in results) == ["no_path", "reached"]
    assert len(list(tmp_path.glob("multirun/*/*/*/trace.mcap"))) == 2


# -- seeds: a bench row's command re-runs its runs ------------------------------------------------


def _rerun(cmd: str):
    from ink.loop.agent import discard
    from ink.record import execute

    return execute(build(compose(shlex.split(cmd)[3:])), discard)


def test_a_symbolic_bench_row_is_rerun_by_its_command():
    from ink.bench.symbolic import run

    (row,) = run(["bwts"], ["v"], 1, 1, (0, 0), (9, 9), {"bwts": ["planner.iterations=300"]}, progress=False)
    assert set(row.__dict__) >= {"planner", "worlds", "mean_steps", "command", "runs"}
    for r in row.runs[::9]:
        assert _rerun(row.command.format(seed=r["seed"], world=r["world"]))[-1].steps == r["steps"]


def test_a_pointenv_bench_row_is_rerun_by_its_command(tmp_path):
    from ink.bench.continuous import run_layout

    row = run_layout("pointenv", "four_rooms", "dstar", 2, 2, 2, [], traces=tmp_path)
    assert row["runs"] == 4 and row["reached_first"] == 4 and row["after_goals_samples_mean"] is not None
    assert row["after_goals_runs"] == sum(r["after_goals_samples"] is not None for r in row["run_details"]) == 4
    for r in row["run_details"]:
        results = _rerun(r["command"])
        assert (results[0].samples, results[-1].samples) == (r["first_goal_samples"], r["after_goals_samples"])
        assert Path(r["trace"]).is_file()


def test_seeds_are_derived_from_the_one_seed():
    from ink.build import Seeds

    a, b = Seeds.of(3), Seeds.of(4)
    assert a == Seeds.of(3) and len({a.env, a.lowlevel, a.planner, a.goals}) == 4 and a.env != b.env


# -- the rest of the list ------------------------------------------------------------------


def test_help_starts_with_a_usage_text():
    res = subprocess.run([sys.executable, "-m", "ink.run", "--help"], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert res.returncode == 0
    head = res.stdout.splitlines()[:6]
    assert head[0].startswith("python -m ink.run:") and any(line.startswith("Usage:") for line in head)
    assert "Exit status" in res.stdout and "logs/run.mcap" in res.stdout


@pytest.mark.parametrize("code", ["import ink.envs.mujoco, gymnasium_robotics",
                                  # the gr_* layouts import gymnasium_robotics' maps before any env
                                  "from ink.envs.layouts import load_layout; load_layout('gr_large'); import ink.envs.mujoco"])
def test_gymnasium_robotics_prints_no_adroit_notice(code):
    res = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert res.returncode == 0 and "Adroit" not in res.stderr + res.stdout


def test_train_writes_under_logs_and_keeps_the_shipped_checkpoint(tmp_path):
    from ink.lowlevel.policy import CHECKPOINT_DIR

    shipped = (CHECKPOINT_DIR / "pointenv.pt").read_bytes()
    res = subprocess.run([sys.executable, "-m", "ink.train", "env=pointenv", "train.total_steps=200",
                          "train.learning_starts=100", "train.eval_every=100", "train.eval_episodes=2",
                          "train.checkpoint_every=100", "train.final_eval_episodes=2", "train.max_goal_end=1.0",
                          f"logs_dir={tmp_path}"],
                         cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    assert (CHECKPOINT_DIR / "pointenv.pt").read_bytes() == shipped
    out = tmp_path / "train" / "pointenv"
    meta = json.loads((out / "pointenv.json").read_text())
    assert (out / "pointenv.pt").is_file() and meta["steps"] == 200
    assert set(meta["success_at_distance_cells"]) == {"0.5", "1.0"}  # evaluated up to its trained reach only


def test_the_grid_config_carries_no_executor_settings():
    assert set(compose([]).env) == {"name", "world", "map_file", "shape", "start", "goal"}
    assert os.path.exists(ROOT / "conf" / "lowlevel" / "ant.yaml")
    assert compose(["env=antmaze"]).lowlevel.name == "ant" and compose(["env=antmaze", "lowlevel=policy"]).lowlevel.name == "policy"


def test_benchmark_smoke_runs_write_their_rows(tmp_path):
    sym, cont = tmp_path / "s.json", tmp_path / "c.json"
    for args, out in ((["symbolic", "--planner", "dstar", "bwts", "--worlds", "h", "--set", "bwts.iterations=100"], sym),
                      (["continuous", "--env", "pointenv", "--layouts", "u", "--seeds", "1", "--pairs", "2",
                        "--goals", "1", "--traces", str(tmp_path / "traces")], cont)):
        res = subprocess.run([sys.executable, "-m", "ink.bench", *args, "--out", str(out)], cwd=ROOT,
                             capture_output=True, text=True, timeout=300)
        assert res.returncode == 0, res.stderr[-2000:]
    rows = json.loads(sym.read_text())
    assert [(r["planner"], r["worlds"], r["n_worlds"]) for r in rows] == [("dstar", "h", 80), ("bwts", "h", 80)]
    assert rows[0]["mean_steps"] == 22.5 and len(rows[1]["runs"]) == 80 and "planner.iterations=100" in rows[1]["command"]
    (row,) = json.loads(cont.read_text())
    assert {"env", "layout", "planner", "first_goal_samples_mean", "after_goals_samples_mean", "run_details"} <= set(row)
    assert row["runs"] == 2 and len(list((tmp_path / "traces").glob("*.mcap"))) == 2


def test_a_bad_bench_option_is_one_line():
    res = subprocess.run([sys.executable, "-m", "ink.bench", "symbolic", "--planner", "bwts", "--worlds", "h",
                          "--set", "bwts.c_e=-1"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and "planner.c_e" in res.stderr and "Traceback" not in res.stderr


def test_the_continuous_bench_as_a_sweep_gives_the_rows_it_gives_inline(tmp_path):
    from ink.bench.continuous import assemble_row, plan_layout, run_layout, sweep_runs

    args = ("pointenv", "four_rooms", "dstar", 2, 2, 1, ["lowlevel=scripted"])
    inline = run_layout(*args)
    planned = plan_layout(*args)
    swept = assemble_row("pointenv", "four_rooms", "dstar", 1, None, ["lowlevel=scripted"], planned,
                         sweep_runs([r["overrides"] for r in planned], "joblib", ["hydra.launcher.n_jobs=2"], tmp_path))
    for key in ("runs", "reached_first", "outcomes_first", "first_goal_samples_mean", "after_goals_samples_mean"):
        assert inline[key] == swept[key], key
    assert [d["goal_samples"] for d in inline["run_details"]] == [d["goal_samples"] for d in swept["run_details"]]
    assert len(list(tmp_path.glob("multirun/*/trace.mcap"))) == 4


def test_the_continuous_plot_draws_rows_whose_runs_stopped_early(tmp_path):
    from ink.bench.continuous import plot

    def row(planner, seqs):
        return {"layout": "hard", "planner": planner, "first_goal_samples_mean": float(np.mean([s[0] for s in seqs])),
                "run_details": [{"goal_samples": s} for s in seqs]}

    out = tmp_path / "fig.png"
    plot([row("dstar", [[60, 30, 20], [70, 25, 22]]), row("sorb", [[5000], [5010, 40, 30]])], str(out))
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_an_ant_run_reports_its_lowest_up_axis_alike_live_and_from_its_trace(tmp_path):
    from ink.bench.antmaze import _row
    from ink.bench.continuous import one_run, results_from_trace
    from ink.envs.mujoco import AntMaze
    from ink.trace import read_trace
    from ink.trace.messages import Subgoal

    overrides = ["env=antmaze", "env.start=[0,0]", "env.goal=[1,0]", "seed=4", "goals=1"]
    live = one_run(overrides, tmp_path / "t.mcap")
    again = results_from_trace(tmp_path / "t.mcap", overrides)
    ups = [AntMaze.up_z(np.r_[np.zeros(3), q]) for m in read_trace(tmp_path / "t.mcap").on(Subgoal.channel)
           for q in np.reshape(m.orientation, (-1, 4))]
    assert live.lowest_up == again.lowest_up == pytest.approx(min(ups))
    assert [g.samples for g in live.goals] == [g.samples for g in again.goals]
    row = {"runs": 3, "reached_first": 2, "outcomes_first": {"reached": 2, "failed": 1}, "layout": "u", "lowlevel": "ant",
           "seconds_per_first_goal": 1.5,
           "run_details": [{"outcome": "reached", "first_goal_samples": 100, "lowest_up": 0.9},
                           {"outcome": "reached", "first_goal_samples": 300, "lowest_up": -0.2},
                           {"outcome": "failed", "first_goal_samples": 50, "lowest_up": -0.05}]}
    assert _row("x", row)["tumbles"] == 2 and _row("x", row)["flips"] == 1
    row["run_details"].append({"outcome": "reached", "first_goal_samples": 800, "lowest_up": 0.9})
    assert _row("x", row)["samples_median"] == 300 and _row("x", row)["samples_mean"] == 400  # of the reached runs only


def _settings(obj, depth: int = 5, seen=None) -> list:
    """Every plain value (numbers, strings, booleans, None) reachable through the attributes of the
    built objects, with the attribute names on the way: what a configured value must change."""
    seen = set() if seen is None else seen
    if isinstance(obj, (bool, int, float, str)) or obj is None:
        return [obj]
    if depth == 0 or id(obj) in seen or isinstance(obj, (np.ndarray, bytes)):
        return []
    if not isinstance(obj, (dict, list, tuple)) and not type(obj).__module__.startswith("ink."):
        return []  # InK's own objects only (a library's internals hold temporary file names)
    seen.add(id(obj))
    if isinstance(obj, dict):
        items = list(obj.items())
        return [v for k, x in items if isinstance(k, str) for v in _settings(x, depth - 1, seen)]
    if isinstance(obj, (list, tuple)):
        return [v for x in obj[:20] for v in _settings(x, depth - 1, seen)]
    try:
        attrs = vars(obj)
    except TypeError:
        return []
    return [(k, v) for k, x in sorted(attrs.items()) for v in _settings(x, depth - 1, seen)]


@pytest.mark.parametrize("base,key,value", [
    (["env=antmaze"], "lowlevel.radius", "0.317"),
    (["env=antmaze"], "lowlevel.carrot", "0.55"),
    (["env=antmaze"], "lowlevel.stochastic", "false"),
    (["env=antmaze"], "lowlevel.unstick_after", "77"),
    (["env=antmaze"], "lowlevel.unstick_steps", "7"),
    (["env=antmaze"], "lowlevel.min_progress", "0.05"),
    (["env=antmaze"], "env.executor.budget", "333"),
    (["env=antmaze"], "env.executor.stall_steps", "33"),
    (["env=antmaze"], "env.executor.min_progress", "0.05"),
    (["env=pointenv"], "lowlevel.radius", "0.317"),
    (["env=pointenv"], "lowlevel.carrot", "1.1"),
    (["env=pointenv"], "env.substeps", "7"),
    (["env=pointenv", "lowlevel=scripted"], "lowlevel.radius", "0.317"),
    (["env=pointenv", "lowlevel=scripted"], "lowlevel.gain", "3.3"),
    (["env=pointenv", "lowlevel=scripted"], "lowlevel.damping", "0.33"),
])
def test_every_low_level_setting_reaches_the_built_run(base, key, value):
    """A configured value that build.py dropped would leave the built low level and env as the
    defaults make them."""
    def built(*extra):
        run = build(compose([*base, *extra]))
        return sorted(map(repr, _settings(run.lowlevel) + _settings(run.env)))

    assert built() != built(f"{key}={value}"), f"{key}={value} changes nothing in the built run"


def test_the_steady_ant_is_the_stage5_checkpoint_acting_deterministically_with_the_ants_unsticking():
    from ink.lowlevel.ant import AntController
    from ink.lowlevel.policy import CHECKPOINT_DIR

    steady = build(compose(["env=antmaze", "env.layout=gr_large", "env.start=null", "env.goal=null",
                            "lowlevel=ant_steady"])).lowlevel.controller
    shipped = build(compose(["env=antmaze"])).lowlevel.controller
    assert isinstance(steady, AntController) and isinstance(shipped, AntController)
    assert steady.inner.path == CHECKPOINT_DIR / "antmaze_stage5.pt" and shipped.inner.path == CHECKPOINT_DIR / "antmaze.pt"
    assert steady.inner.stochastic is False and shipped.inner.stochastic is True
    assert steady.inner.action_scale == pytest.approx(0.6) and shipped.inner.action_scale == pytest.approx(0.7)
    assert (steady.unstick_after, steady.unstick_steps) == (shipped.unstick_after, shipped.unstick_steps)
