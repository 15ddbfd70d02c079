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
