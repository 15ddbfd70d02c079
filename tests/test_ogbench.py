"""env=ogbench: OGBench's own mazes, bodies and tasks behind InK's maze env protocol (skipped
where the ogbench extra is not installed: pip install -e ".[ogbench]")."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ogbench = pytest.importorskip("ogbench")

ROOT = Path(__file__).resolve().parents[1]


def test_the_layout_is_ogbenchs_maze_map_and_a_task_its_start_and_goal():
    from ink_ogbench import env as og

    env = ogbench.make_env_and_datasets("pointmaze-giant-navigate-v0", env_only=True).unwrapped
    maze = np.asarray(env.maze_map)
    lay = og.layout("og_giant", task=3)
    assert lay.shape == (maze.shape[0] - 2, maze.shape[1] - 2)
    for (x, y) in [(0, 0), (5, 3), (13, 9)]:
        assert lay.walls[y, x] == (maze[y + 1, x + 1] == 1)  # no flip: InK's y goes up with OGBench's i
    init, goal = env.task_infos[2]["init_ij"], env.task_infos[2]["goal_ij"]
    assert lay.pair == ((init[1] - 1, init[0] - 1), (goal[1] - 1, goal[0] - 1))
    maze_env = og.OGBenchMaze("point", lay)
    obs, _ = maze_env.reset(seed=0)
    assert maze_env.cell_of(obs) == lay.pair[0]  # the body starts in the task's cell (OGBench's noise is < half a cell)
    assert np.allclose(maze_env.abstraction.center(lay.pair[1]), env.ij_to_xy(goal))


def test_a_scripted_point_reaches_an_ogbench_task_and_the_run_reproduces(tmp_path):
    # seed 9: OGBench's noise puts this episode's goal point 1.11 from the goal cell's centre
    res = subprocess.run([sys.executable, "-m", "ink.run", "env=ogbench", "env.layout=og_medium", "env.task=2", "seed=9",
                          "lowlevel=scripted", f"logs_dir={tmp_path}"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0 and "dstar on ogbench" in res.stdout, res.stderr[-2000:]
    # reached = OGBench's success: the last position within goal_tol of its goal point, as OGBench's own
    # env (made and reset directly with the task and the run's env seed) places it
    from ink.build import build
    from ink.compose import compose
    from ink.trace import read_trace

    last = np.array(read_trace(tmp_path / "run.mcap").on("/subgoal")[-1].positions[-2:])
    seed = build(compose(["env=ogbench", "env.layout=og_medium", "env.task=2", "seed=9", "lowlevel=scripted"])).seeds.env
    og = ogbench.make_env_and_datasets("pointmaze-medium-navigate-v0", env_only=True).unwrapped
    np.random.seed(seed % 2**32)
    og.action_space.seed(seed % 2**32)
    og.reset(seed=seed, options={"task_id": 2})
    assert np.linalg.norm(last - og.cur_goal_xy) <= og._goal_tol
    rep = subprocess.run([sys.executable, "-m", "replay", "reproduce", str(tmp_path / "run.mcap")], cwd=ROOT,
                         capture_output=True, text=True, timeout=300)
    assert rep.returncode == 0 and "identical" in rep.stdout, rep.stdout + rep.stderr


def test_bad_ogbench_settings_are_one_line():
    for overrides, needle in ((["env.layout=four_rooms"], "env=ogbench runs OGBench's own mazes"),
                              (["env.task=9"], "OGBench's medium maze has tasks 1 to 5"),
                              (["env.body=humanoid"], "env.body")):
        res = subprocess.run([sys.executable, "-m", "ink.run", "env=ogbench", "lowlevel=scripted", *overrides], cwd=ROOT,
                             capture_output=True, text=True, timeout=300)
        assert res.returncode == 2 and needle in res.stderr and "Traceback" not in res.stderr, (overrides, res.stderr)


def test_a_task_sequence_begins_each_goal_at_its_tasks_start_and_keeps_the_map(tmp_path):
    """env.tasks (InK's incremental protocol): one run, OGBench's tasks in order, each goal from
    OGBench's reset at its own task's start (not where the goal before ended), the map carried over;
    the trace reproduces and the closed-loop re-run equals it goal by goal."""
    from ink.core.grid import UNKNOWN
    from ink_ogbench import env as og
    from replay.rebuild import load

    tasks = [2, 4, 1]
    res = subprocess.run([sys.executable, "-m", "ink.run", "env=ogbench", "env.layout=og_medium", f"env.tasks=[{','.join(map(str, tasks))}]",
                          "seed=3", "lowlevel=scripted", f"logs_dir={tmp_path}"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    rec = load(tmp_path / "run.mcap")
    tasks_of = ogbench.make_env_and_datasets("pointmaze-medium-navigate-v0", env_only=True).unwrapped.task_infos
    assert [ep.end.outcome for ep in rec.episodes] == ["reached"] * 3
    for ep, t in zip(rec.episodes, tasks):  # OGBench's own task list, read apart from InK's layout()
        (i0, j0), (i1, j1) = tasks_of[t - 1]["init_ij"], tasks_of[t - 1]["goal_ij"]
        assert (tuple(ep.start), tuple(ep.goal)) == ((j0 - 1, i0 - 1), (j1 - 1, i1 - 1))
    assert tuple(rec.episodes[1].start) != tuple(rec.episodes[0].goal)  # a reset, not a walk on
    for before, after in zip(rec.episodes, rec.episodes[1:]):  # what a goal learned, the next one starts with
        learned = before.initial.cells != after.initial.cells
        assert learned.any() and (before.initial.cells[learned] == UNKNOWN).all()
    rep = subprocess.run([sys.executable, "-m", "replay", "reproduce", str(tmp_path / "run.mcap")], cwd=ROOT,
                         capture_output=True, text=True, timeout=300)
    assert rep.returncode == 0 and "identical" in rep.stdout and "warning" not in rep.stderr, rep.stdout + rep.stderr
    from replay.compare import closed_loop

    rows = closed_loop(rec, "dstar", [], lowlevel=True)
    assert [(r.outcome, r.samples) for r in rows] == [(ep.end.outcome, ep.end.samples) for ep in rec.episodes]
    assert og.layout("og_medium", tasks[0]).pair == (tuple(rec.world.start), tuple(rec.world.goal))


@pytest.mark.parametrize("overrides, needle", [
    (["env.tasks=[1,2]", "goals=3"], "leave goals=1 and revisit=false"),
    (["env.tasks=[1,2]", "revisit=true"], "leave goals=1 and revisit=false"),
    (["env.tasks=[1,0]"], "numbered from 1"),
    (["env.tasks=[1,9]"], "OGBench's medium maze has tasks 1 to 5"),
    (["env.tasks=[1,2]", "env.start=[0,0]"], "leave env.start and env.goal null"),
])
def test_bad_task_sequences_are_one_line(overrides, needle):
    res = subprocess.run([sys.executable, "-m", "ink.run", "env=ogbench", "lowlevel=scripted", *overrides], cwd=ROOT,
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 2 and needle in res.stderr and "Traceback" not in res.stderr, (overrides, res.stderr)


def test_the_bench_protocols_agree_on_the_first_task_and_incremental_is_the_users_one_run(tmp_path):
    """``python -m ink.bench ogbench --protocol incremental``'s five rows are the five goals of the one
    run its command names (read from that run's own trace); its first task is the same episode as
    OGBench's protocol's (the same reset, the map unknown at its start)."""
    import json
    import shlex

    from ink.trace import read_trace

    out = {}
    for protocol in ("unknown", "incremental"):
        res = subprocess.run([sys.executable, "-m", "ink.bench", "ogbench", "--mazes", "medium", "--body", "point",
                              "--seeds", "1", "--protocol", protocol, "--out", str(tmp_path / f"{protocol}.json")],
                             cwd=ROOT, capture_output=True, text=True, timeout=600)
        assert res.returncode == 0, res.stderr[-2000:]
        out[protocol] = {r["task"]: r for r in json.loads((tmp_path / f"{protocol}.json").read_text())}
    inc, unk = out["incremental"], out["unknown"]
    assert inc["task1"]["runs_detail"] == [{**unk["task1"]["runs_detail"][0], "command": inc["task1"]["runs_detail"][0]["command"]}]
    cmd = inc["task1"]["runs_detail"][0]["command"]
    assert all(inc[f"task{t}"]["runs_detail"][0]["command"] == cmd for t in range(1, 6)) and "env.tasks=[1,2,3,4,5]" in cmd
    argv = shlex.split(cmd)
    assert argv[:3] == ["python", "-m", "ink.run"]
    run = subprocess.run([sys.executable, *argv[1:], f"logs_dir={tmp_path}"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    ends = [m for m in read_trace(tmp_path / "run.mcap").on("/episode") if m.outcome != "running"]
    assert [(m.outcome, m.samples) for m in ends] == [(inc[f"task{t}"]["runs_detail"][0]["outcome"],
                                                       inc[f"task{t}"]["runs_detail"][0]["samples"]) for t in range(1, 6)]
    assert inc["all"]["successes"] == sum(m.outcome == "reached" and m.samples <= 1000 for m in ends)


def test_the_bench_runs_the_seeds_from_seed0():
    """``--seed0 S --seeds N``: the seeds S .. S + N - 1 of every task, in order (a checkpoint chosen on
    some seeds is then reported on others)."""
    from ink.bench.ogbench import evaluate

    class Bar:
        n = 0

        def update(self, k: int) -> None:
            self.n += k

    for seed0, protocol in ((7, "unknown"), (0, "unknown"), (3, "incremental")):
        bar = Bar()
        rows = evaluate(["medium"], "point", 2, "dstar", [], bar, protocol, seed0=seed0)
        for row in rows[:-1]:
            assert [f"seed={seed0}" in r["command"].split() for r in row["runs_detail"]] == [True, False]
            assert [f"seed={seed0 + 1}" in r["command"].split() for r in row["runs_detail"]] == [False, True]
        assert bar.n == 10 and rows[-1]["runs"] == 10


@pytest.mark.parametrize("maze", ["medium", "large", "giant"])
def test_the_og_mazes_prior_holds_ogbenchs_maze_every_way_round(maze):
    """planner.belief=og_mazes on an OGBench maze's grid: that maze (from OGBench's own maze_map,
    read apart from InK's layout) exactly in its four mirror images, the other two only stretched."""
    from ink.envs.priors import named_belief

    inner = np.asarray(ogbench.make_env_and_datasets(f"pointmaze-{maze}-navigate-v0", env_only=True).unwrapped.maze_map)[1:-1, 1:-1] == 1
    b = named_belief("og_mazes", inner.shape)
    held = {w.tobytes() for w in b.walls}
    assert b.shape == inner.shape and len(held) == len(b)
    for mirror in (inner, inner[:, ::-1], inner[::-1], inner[::-1, ::-1]):
        assert np.ascontiguousarray(mirror).tobytes() in held
    assert [lab for lab in b.labels if lab.startswith(f"og_{maze}")] == [f"og_{maze}{f}" for f in ("", " flipped lr", " flipped ud", " flipped lr+ud")]
    assert len(b) == 12


def test_an_ogbench_run_exports_as_a_minari_dataset_step_for_step(tmp_path, monkeypatch):
    """replay export on env=ogbench: one episode a goal with the trace's samples as its steps, and
    the line says why there is no env to recover (it said "the point env is InK's own")."""
    import minari

    from ink.trace import read_trace
    from replay.export import export

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    res = subprocess.run([sys.executable, "-m", "ink.run", "env=ogbench", "env.layout=og_medium", "env.tasks=[2,4]",
                          "seed=1", "lowlevel=scripted", f"logs_dir={tmp_path}"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    done = export([tmp_path / "run.mcap"], "ink/og-medium-v0", progress=False)
    assert "no env_spec: OGBench's env is made by the ogbench package" in done.text()
    ends = [m for m in read_trace(tmp_path / "run.mcap").on("/episode") if m.outcome != "running"]
    eps = list(minari.load_dataset("ink/og-medium-v0").iterate_episodes())
    assert [len(ep.actions) for ep in eps] == [m.samples for m in ends]


def test_a_last_leg_driven_again_in_the_goal_cell_is_no_planners_decision_in_compare(tmp_path):
    """The shipped ant on giant task 4, seed 0 (the prior) bumps the wall beyond the goal short of
    OGBench's goal point, so the loop drives the last leg again from the goal cell: the run is
    reached only on OGBench's success there, and ``replay compare``'s open loop asks its planners
    at every recorded decision but that one."""
    import json

    from ink.trace import read_trace

    run = subprocess.run([sys.executable, "-m", "ink.run", "env=ogbench", "env.layout=og_giant", "env.body=ant",
                          "env.task=4", "seed=0", "planner=bwts", "planner.belief=og_mazes", "lowlevel=policy",
                          "env.executor.handover=0.45", f"logs_dir={tmp_path}"], cwd=ROOT, capture_output=True,
                         text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    subgoals = read_trace(tmp_path / "run.mcap").on("/subgoal")
    again = [s for s in subgoals if s.from_cell == s.cell]
    assert again and all(s.cell == [11, 4] for s in again)  # the goal cell
    assert [e.kind for e in subgoals[-1].events] == ["reached"] and subgoals[-1].from_cell == [11, 4]
    res = subprocess.run([sys.executable, "-m", "replay", "compare", str(tmp_path / "run.mcap"), "--planners", "dstar",
                          "--modes", "open_loop", "--out", str(tmp_path / "rows.json")], cwd=ROOT, capture_output=True,
                         text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    rows = [r for r in json.loads((tmp_path / "rows.json").read_text()) if r["mode"] == "open_loop"]
    assert [r["decisions"] for r in rows] == [len(subgoals) - len(again)]
