import numpy as np
import pytest

from ink.agent import Agent
from ink.envs.layouts import parse_layout
from ink.envs.pointenv import PointEnv
from ink.grid import WALL, GridMap
from ink.lowlevel.continuous import MonitoredExecutor, ScriptedController
from ink.lowlevel.policy import CHECKPOINT_DIR, PolicyController
from ink.monitor import observations
from ink.planners import make_planner

SMALL = """
.....
.###.
...#.
.#...
"""


class Frozen:
    """A controller that never moves the agent."""

    name = "frozen"

    def act(self, obs, target):
        return np.zeros(2)


def run(controller, planner="dstar", seed=0):
    layout = parse_layout(SMALL)
    env = PointEnv(layout, resize=2, noise=0.1)
    start, goal = (0, 0), (4, 3)
    obs, _ = env.reset(seed=seed, options={"start": start, "goal": goal})
    knowledge = GridMap.unknown(env.grid_shape)
    agent = Agent(env, make_planner(planner), MonitoredExecutor(controller), knowledge)
    obs, result = agent.run_goal(obs, goal)
    return env, knowledge, result


def test_loop_reaches_goal_with_scripted_low_level():
    env, knowledge, result = run(ScriptedController())
    assert result.reached and result.samples > result.steps
    known_walls = np.argwhere(knowledge.cells == WALL)
    assert all(env.walls[y, x] for y, x in known_walls), "only true walls are learned"


def test_loop_reaches_goal_with_shipped_sac_low_level():
    controller = PolicyController(CHECKPOINT_DIR / "pointenv.pt")
    for seed in (0, 1):
        _, _, result = run(controller, seed=seed)
        assert result.reached


def test_monitor_turns_a_blocked_subgoal_into_a_wall():
    layout = parse_layout("...\n.#.\n...\n")
    env = PointEnv(layout, resize=2, noise=0.0)
    obs, _ = env.reset(options={"start": (1, 0), "goal": (1, 2)})
    ex_obs, ex = MonitoredExecutor(ScriptedController()).execute(env, obs, (1, 1))
    assert [e.kind for e in ex.events] == ["bump"] and ex.events[0].cell == (1, 1)
    knowledge = GridMap.unknown(env.grid_shape)
    agent = Agent(env, make_planner("dstar"), MonitoredExecutor(ScriptedController()), knowledge)
    agent._learn(observations(ex))
    assert knowledge[(1, 1)] == WALL and ex.cell == (1, 0)


def test_brushing_a_known_wall_does_not_stop_the_low_level():
    class Brushing(PointEnv):
        """Reports contact with cell (0, 1) on its first steps, like an ant's legs along a corridor side."""

        def step(self, action):
            obs, r, term, trunc, info = super().step(action)
            self.n = getattr(self, "n", 0) + 1
            return obs, r, term, trunc, {**info, "collision": (0, 1) if self.n <= 3 else info["collision"]}

    layout = parse_layout("#..\n...\n")
    for known_wall in (False, True):
        env = Brushing(layout, resize=2, noise=0.0)
        obs, _ = env.reset(options={"start": (0, 0), "goal": (2, 0)})
        knowledge = GridMap.unknown(env.grid_shape)
        if known_wall:
            knowledge.set((0, 1), WALL)
        _, ex = MonitoredExecutor(ScriptedController()).execute(env, obs, (1, 0), knowledge)
        if known_wall:
            assert [e.kind for e in ex.events] == ["reached"], "a known wall is no news"
        else:
            assert [(e.kind, e.cell) for e in ex.events] == [("bump", (0, 1))] and ex.samples == 1


def test_a_stall_is_followed_by_random_actions_that_count_as_samples():
    env = PointEnv(parse_layout("...\n"), resize=2, noise=0.0)
    obs, _ = env.reset(options={"start": (0, 0), "goal": (2, 0)})
    start = obs.copy()
    obs, ex = MonitoredExecutor(Frozen(), stall_steps=5, unstick_steps=4, seed=0).execute(env, obs, (1, 0))
    assert [e.kind for e in ex.events] == ["stalled"] and ex.samples == 9
    assert not np.allclose(obs, start), "the random actions moved the agent"


def test_stall_is_reported_when_no_progress():
    env = PointEnv(parse_layout("...\n"), resize=2, noise=0.0)
    obs, _ = env.reset(options={"start": (0, 0), "goal": (2, 0)})
    _, ex = MonitoredExecutor(Frozen(), stall_steps=5).execute(env, obs, (1, 0))
    assert [e.kind for e in ex.events] == ["stalled"] and ex.samples == 5
    assert observations(ex) == [((0, 0), 1)], "a stall is reported but does not make the subgoal a wall"


def test_inkbwts_reaches_goal_on_grid_with_generated_beliefs():
    from ink.belief import world_from_spec
    from ink.evaluate import run_world
    from ink.planners.bwts import InkBWTSPlanner

    planner = InkBWTSPlanner(iterations=200, rebuild_iterations=50)
    steps, outcome, _ = run_world(planner, world_from_spec("v:5:2", (7, 7)), (0, 0), (6, 6))
    assert outcome == "reached" and steps >= 12 and planner.generations >= 2


def test_hydra_run_on_pointenv_with_goal_sequence(tmp_path):
    from pathlib import Path

    from hydra import compose, initialize_config_dir

    from ink import run as ink_run
    from ink.trace import read_trace

    conf = str(Path(__file__).resolve().parent.parent / "conf")
    with initialize_config_dir(config_dir=conf, version_base=None):
        cfg = compose(config_name="config", overrides=["planner=dstar", "env=pointenv", "env.layout=u",
                                                       "lowlevel=policy", "goals=3", f"logs_dir={tmp_path}"])
    summary = ink_run.execute(cfg, tmp_path / "t.mcap")
    assert summary["goals_reached"] == 3
    trace = read_trace(tmp_path / "t.mcap")
    ends = [m for m in trace.on("/episode") if m.outcome != "running"]
    assert [m.goal_index for m in ends] == [0, 1, 2] and all(m.outcome == "reached" for m in ends)
    assert len(trace.on("/lowlevel/state")) == sum(m.samples for m in ends)


def test_scripted_ant_is_refused(tmp_path):
    from pathlib import Path

    from hydra import compose, initialize_config_dir

    from ink import run as ink_run

    conf = str(Path(__file__).resolve().parent.parent / "conf")
    with initialize_config_dir(config_dir=conf, version_base=None):
        cfg = compose(config_name="config", overrides=["env=antmaze", "lowlevel=scripted"])
    with pytest.raises(ValueError, match="point envs only"):
        ink_run.execute(cfg, tmp_path / "t.mcap")


def test_a_low_level_that_breaks_down_ends_the_goal_as_failed():
    class Toppling(PointEnv):
        """A point env whose agent 'flips' after 3 steps, like an ant on its back."""

        def flipped(self, obs):
            self.n = getattr(self, "n", 0) + 1
            return self.n >= 3

    env = Toppling(parse_layout(SMALL), resize=2, noise=0.0)
    obs, _ = env.reset(options={"start": (0, 0), "goal": (4, 3)})
    agent = Agent(env, make_planner("dstar"), MonitoredExecutor(ScriptedController()), GridMap.unknown(env.grid_shape))
    _, result = agent.run_goal(obs, (4, 3))
    assert result.outcome == "failed" and result.steps <= 3, "ends at the breakdown, not at the step cap"
