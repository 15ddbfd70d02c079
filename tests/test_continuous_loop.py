import numpy as np
import pytest

from ink.core.grid import WALL, GridMap
from ink.envs.layouts import parse_layout
from ink.envs.pointenv import PointEnv
from ink.loop.agent import Agent
from ink.lowlevel.monitor import observations
from ink.lowlevel.continuous import MonitoredExecutor, ScriptedController
from ink.lowlevel.policy import CHECKPOINT_DIR, PolicyController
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
    trained_reach = float("inf")

    def start(self, obs, target):
        pass

    def act(self, obs, target):
        return np.zeros(2)


def executor(controller, stall_steps=30, budget=200):
    """The point env's executor settings (conf/env/pointenv.yaml)."""
    return MonitoredExecutor(controller, radius=0.25, stall_steps=stall_steps, budget=budget, min_progress=0.02)


def run(controller, planner="dstar", seed=0):
    layout = parse_layout(SMALL)
    env = PointEnv(layout, resize=2, noise=0.1, substeps=10)
    start, goal = (0, 0), (4, 3)
    obs, _ = env.reset(seed=seed, options={"start": start, "goal": goal})
    knowledge = GridMap.unknown(env.grid_shape)
    agent = Agent(env, make_planner(planner), executor(controller), knowledge)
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
    env = PointEnv(layout, resize=2, noise=0.0, substeps=10)
    obs, _ = env.reset(options={"start": (1, 0), "goal": (1, 2)})
    ex_obs, ex = executor(ScriptedController()).execute(env, obs, (1, 1))
    assert [e.kind for e in ex.events] == ["bump"] and ex.events[0].cell == (1, 1)
    knowledge = GridMap.unknown(env.grid_shape)
    agent = Agent(env, make_planner("dstar"), executor(ScriptedController()), knowledge)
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
        env = Brushing(layout, resize=2, noise=0.0, substeps=10)
        obs, _ = env.reset(options={"start": (0, 0), "goal": (2, 0)})
        knowledge = GridMap.unknown(env.grid_shape)
        if known_wall:
            knowledge.set((0, 1), WALL)
        _, ex = executor(ScriptedController()).execute(env, obs, (1, 0), knowledge)
        if known_wall:
            assert [e.kind for e in ex.events] == ["reached"], "a known wall is no news"
        else:
            assert [(e.kind, e.cell) for e in ex.events] == [("bump", (0, 1))] and ex.samples == 1


def ant_conf(**changes):
    """The shipped ant's settings (conf/lowlevel/ant.yaml, validated) with ``changes``."""
    import dataclasses

    from ink.compose import compose
    from ink.config import validate

    shipped = validate(compose(["env=antmaze"])).lowlevel
    return dataclasses.replace(shipped, **changes)


class Stubborn(ScriptedController):
    """Stays put while aimed at the subgoal; walks (scripted) toward any other aim."""

    def __init__(self, subgoal):
        super().__init__()
        self.subgoal, self.aims = np.asarray(subgoal, dtype=float), []

    def act(self, obs, target):
        self.aims.append(np.asarray(target, dtype=float).copy())
        return np.zeros(2) if np.allclose(target, self.subgoal) else super().act(obs, target)


def test_unsticking_moves_a_stalled_body_with_monitored_steps_of_its_own_gait():
    from ink.lowlevel.ant import AntController

    env = PointEnv(parse_layout("\n".join(["....."] * 5)), resize=2, noise=0.0, substeps=10)
    obs, _ = env.reset(options={"start": (2, 2), "goal": (4, 2)})
    start = obs.copy()
    walker = Stubborn(env.abstraction.center((4, 2)))
    ctrl = AntController(walker, env.abstraction, ant_conf(radius=0.25, unstick_after=5, unstick_steps=4), seed=0)
    obs, ex = executor(ctrl, stall_steps=12).execute(env, obs, (4, 2))
    assert [e.kind for e in ex.events] == ["stalled"] and ex.samples == len(ex.positions) >= 12
    assert np.allclose(ex.positions[4], start) and not np.allclose(ex.positions[6], start), \
        "frozen for 5 steps, then the walker's own gait: every step is a monitored sample"
    assert not np.allclose(obs, start), "the unsticking moved the agent"
    off = [a for a in walker.aims if not np.allclose(a, walker.subgoal)]
    assert off and all(np.isclose(np.linalg.norm(a - start[:2]), 0.5 * env.abstraction.cell_size) for a in off[:4]), \
        "each unsticking aims half a cell from where the ant stalled"


def test_unsticking_uses_the_walkers_gait_toward_a_point_half_a_cell_off():
    from ink.lowlevel.ant import AntController

    class Aims(Frozen):  # never moves; records where it is sent
        def __init__(self):
            self.aims = []

        def act(self, obs, target):
            self.aims.append(np.asarray(target, dtype=float).copy())
            return np.zeros(2)

    env = PointEnv(parse_layout("\n".join(["....."] * 5)), resize=2, noise=0.0, substeps=10)
    obs, _ = env.reset(options={"start": (2, 2), "goal": (4, 2)})
    goal = np.array([9.0, 9.0])
    walker = Aims()
    ctrl = AntController(walker, env.abstraction, ant_conf(unstick_after=3, unstick_steps=4), seed=0)
    ctrl.start(obs, goal)
    actions = [ctrl.act(obs, goal) for _ in range(14)]
    assert all(np.allclose(a, 0.0) for a in actions), "every action is the walker's: no random torque"
    off = [np.linalg.norm(a - obs[:2]) for a in walker.aims]
    aimed_at_goal = [np.allclose(a, goal) for a in walker.aims]
    # 3 steps toward the goal (the first sets the best distance), then the stall's step and 3 more
    # toward one wander point, then the goal again
    assert all(aimed_at_goal[:3]) and not any(aimed_at_goal[3:7]) and aimed_at_goal[7]
    assert np.allclose(off[3:7], 0.5 * env.abstraction.cell_size) and all(np.allclose(walker.aims[3], a) for a in walker.aims[3:7])
    # with unstick_steps=0 it never leaves the goal
    walker = Aims()
    ctrl = AntController(walker, env.abstraction, ant_conf(unstick_after=3, unstick_steps=0), seed=0)
    ctrl.start(obs, goal)
    [ctrl.act(obs, goal) for _ in range(14)]
    assert all(np.allclose(a, goal) for a in walker.aims)


def test_stall_is_reported_when_no_progress():
    env = PointEnv(parse_layout("...\n"), resize=2, noise=0.0, substeps=10)
    obs, _ = env.reset(options={"start": (0, 0), "goal": (2, 0)})
    _, ex = executor(Frozen(), stall_steps=5).execute(env, obs, (1, 0))
    assert [e.kind for e in ex.events] == ["stalled"] and ex.samples == 5
    assert observations(ex) == [((0, 0), 1)], "a stall is reported but does not make the subgoal a wall"


def test_inkbwts_reaches_goal_on_grid_with_generated_beliefs():
    from ink.core.belief import world_from_spec
    from ink.loop.evaluate import run_world
    from ink.planners.bwts_planners import InkBWTSPlanner
    from ink.trace import KnowledgeUpdate, Subgoal

    walls = world_from_spec("v:5:2", (7, 7))
    planner = make_planner("bwts", iterations=200, rebuild_iterations=50)
    assert isinstance(planner, InkBWTSPlanner), "no prior: InK-BWTS"
    msgs = []
    steps, outcome, _ = run_world(planner, walls, (0, 0), (6, 6), emit=msgs.append)
    bumps = [tuple(e.cell) for m in msgs if isinstance(m, Subgoal) for e in m.events if e.kind == "bump"]
    learned = [tuple(m.cell) for m in msgs if isinstance(m, KnowledgeUpdate) and m.value == "wall"]
    assert outcome == "reached" and planner.generations >= 2, "a new wall regenerates the belief set"
    assert bumps and sorted(bumps) == sorted(learned) and len(set(bumps)) == len(bumps), \
        "every bump teaches a new wall: no wall is bumped twice"
    assert all(walls[y, x] for x, y in learned)
    moves = steps - len(bumps)
    assert moves >= 12 and (moves - 12) % 2 == 0, "moves = the 12-step shortest path plus detours (even on a grid)"


def test_run_on_pointenv_with_goal_sequence(tmp_path):
    from ink.compose import compose
    from ink.record import record
    from ink.trace import read_trace

    cfg = compose(["planner=dstar", "env=pointenv", "env.layout=u", "lowlevel=policy", "goals=3", f"logs_dir={tmp_path}"])
    _, results = record(cfg, tmp_path / "t.mcap")
    assert [r.outcome for r in results] == ["reached"] * 3
    trace = read_trace(tmp_path / "t.mcap")
    ends = [m for m in trace.on("/episode") if m.outcome != "running"]
    assert [m.goal_index for m in ends] == [0, 1, 2] and all(m.outcome == "reached" for m in ends)
    assert sum(s.samples for s in trace.on("/subgoal")) == sum(m.samples for m in ends)


def test_scripted_ant_is_refused():
    from ink.build import build
    from ink.compose import compose
    from ink.config import ConfigError

    with pytest.raises(ConfigError, match="point envs only"):
        build(compose(["env=antmaze", "lowlevel=scripted"]))


def test_a_low_level_that_breaks_down_ends_the_goal_as_failed():
    class Toppling(PointEnv):
        """A point env whose agent 'flips' after 3 steps, like an ant on its back."""

        def failed(self, obs):
            self.n = getattr(self, "n", 0) + 1
            return self.n >= 3

    env = Toppling(parse_layout(SMALL), resize=2, noise=0.0, substeps=10)
    obs, _ = env.reset(options={"start": (0, 0), "goal": (4, 3)})
    agent = Agent(env, make_planner("dstar"), executor(ScriptedController()), GridMap.unknown(env.grid_shape))
    _, result = agent.run_goal(obs, (4, 3))
    assert result.outcome == "failed" and result.steps <= 3, "ends at the breakdown, not at the step cap"


class Wobbly:
    """A recovery whose body is down from the first step and then stands, falls back, and stands:
    ``pattern`` is whether it stands at each recovery step."""

    def __init__(self, pattern, hold):
        self.pattern, self.hold, self.limit, self.calls, self.tips = list(pattern), hold, 100, 0, 0

    def tipped(self, obs):
        self.tips += 1
        return self.tips == 1  # only the first step tips it

    def standing(self, obs):
        self.calls += 1
        return self.pattern[self.calls - 1] if self.calls <= len(self.pattern) else True

    def start(self, obs):
        pass

    def act(self, obs):
        return np.zeros(2)


def test_righted_needs_hold_steps_standing_in_a_row_counted_again_after_each_wobble():
    """hold=3: standing 2 steps, down 1, then 3: righted on the 6th recovery step (step index 6,
    the fall at 0), not the 4th, where a count not reset by the wobble would reach 3."""
    from ink.trace.messages import Event

    class Walker(Frozen):
        def __init__(self):
            self.recovery = Wobbly([True, True, False, True, True, True], hold=3)

    layout = parse_layout(SMALL)
    env = PointEnv(layout, resize=2, noise=0.0, substeps=10)
    obs, _ = env.reset(seed=0, options={"start": (0, 0), "goal": (4, 3)})
    _, ex = executor(Walker(), budget=20).execute(env, obs, (1, 0))
    kinds = [(e.kind, e.at) for e in ex.events]
    assert kinds[:2] == [(Event.FELL, 0), (Event.RIGHTED, 6)], kinds


def test_the_damped_scripted_controller_is_gain_times_the_error_less_damping_times_velocity():
    c = ScriptedController(gain=2.0, damping=0.5, velocity=lambda obs: np.asarray(obs[2:4]))
    obs = np.array([1.0, 1.0, 0.4, -0.2])
    assert np.allclose(c.act(obs, np.array([1.2, 1.1])), [2 * 0.2 - 0.5 * 0.4, 2 * 0.1 + 0.5 * 0.2])
    assert np.allclose(c.act(obs, np.array([5.0, -5.0])), [1.0, -1.0])  # clipped to the action bounds


class Mover(Frozen):
    """Straight at the target for ``moving`` steps, then still."""

    def __init__(self, moving):
        self.moving, self.t = moving, 0

    def act(self, obs, target):
        self.t += 1
        return np.clip(target - obs[:2], -1, 1) if self.t <= self.moving else np.zeros(2)


def test_a_stall_is_reported_stall_steps_after_the_last_progress_and_passed_cells_are_not_repeated():
    """A body that makes progress for 3 steps and then stops is stalled after exactly stall_steps
    more steps; the cells it passed are listed once each, in order."""
    layout = parse_layout(SMALL)
    env = PointEnv(layout, resize=2, noise=0.0, substeps=10)
    obs, _ = env.reset(seed=0, options={"start": (0, 0), "goal": (4, 3)})
    _, ex = executor(Mover(3), stall_steps=10, budget=100).execute(env, obs, (0, 3))  # column x = 0 is free
    assert ex.events[-1].kind == "stalled" and len(ex.positions) == 3 + 10
    cells = [env.abstraction.cell_of(p) for p in ex.positions]
    runs = [c for i, c in enumerate(cells) if i == 0 or c != cells[i - 1]]
    assert ex.passed == runs and len(ex.passed) == len(set(ex.passed))


def test_a_target_point_near_the_cells_edge_is_reached_only_inside_the_cell():
    """A subgoal's target point (planner.subgoals=polyline) just inside the edge the body comes
    from: within ``radius`` of it is not enough while the body is still in the cell before; the
    execution ends inside the subgoal's cell (a mutation survivor made in_cell need the hand-over)."""
    layout = parse_layout(SMALL)
    env = PointEnv(layout, resize=2, noise=0.0, substeps=10)
    obs, _ = env.reset(seed=0, options={"start": (0, 0), "goal": (4, 3)})
    # from (0, 0) to the cell above it (column x = 0 is free), aiming 0.02 cells past its lower edge
    class Creep(Frozen):  # straight at the target, 0.02 world units a step: within radius while still below
        def act(self, obs, target):
            d = target - obs[:2]
            return 0.02 * d / max(np.linalg.norm(d), 1e-9)

    _, ex = executor(Creep(), budget=400).execute(env, obs, (0, 1), target=(0.5, 1.02))
    assert ex.events[-1].kind == "reached" and ex.cell == (0, 1)
    assert env.abstraction.cell_of(ex.positions[-1]) == (0, 1)


def test_after_a_righting_progress_is_measured_from_where_the_body_stands():
    """Once the body stands again, the stall count starts afresh from its distance to the target
    then: a walker that creeps on toward it is not stalled, and reaches it (a mutation survivor
    took the baseline as ``pos % target``, so that no step counted as progress)."""
    from ink.trace.messages import Event

    class Walker(Frozen):
        def __init__(self):
            self.recovery = Wobbly([True, True, True], hold=3)

        def act(self, obs, target):  # 0.1 world units a step straight at the target
            d = target - obs[:2]
            return 0.1 * d / max(np.linalg.norm(d), 1e-9)

    layout = parse_layout(SMALL)
    env = PointEnv(layout, resize=2, noise=0.0, substeps=10)
    obs, _ = env.reset(seed=0, options={"start": (0, 0), "goal": (4, 3)})
    _, ex = executor(Walker(), stall_steps=5, budget=400).execute(env, obs, (0, 1))  # the free cell above
    kinds = [e.kind for e in ex.events]
    assert kinds == [Event.FELL, Event.RIGHTED, Event.REACHED], kinds


def test_a_body_still_after_its_righting_stalls_stall_steps_later():
    from ink.trace.messages import Event

    class Still(Frozen):
        def __init__(self):
            self.recovery = Wobbly([True, True, True], hold=3)

    layout = parse_layout(SMALL)
    env = PointEnv(layout, resize=2, noise=0.0, substeps=10)
    obs, _ = env.reset(seed=0, options={"start": (0, 1), "goal": (4, 3)})  # a body at (1, 3), not at 1s and 0s
    _, ex = executor(Still(), stall_steps=5, budget=400).execute(env, obs, (0, 2))
    (fell, righted, stalled) = ex.events
    assert (fell.kind, righted.kind, stalled.kind) == (Event.FELL, Event.RIGHTED, Event.STALLED)
    assert len(ex.positions) == righted.at + 1 + 5, "five steps without progress from where it stood up"


def test_an_env_with_legs_begins_each_goal_at_its_start_and_keeps_the_map(monkeypatch):
    """The env's own goal sequence (``legs``, as OGBench's ``env.tasks`` gives it; here a point env
    given one): each goal after the first begins with a reset at its start (not where the goal
    before ended), the map learned so far kept; ``goals`` must then stay 1."""
    import ink.build as B
    from ink.compose import compose
    from ink.config import ConfigError
    from ink.record import execute

    layout = B.load_layout("four_rooms")
    free = layout.free_cells()
    legs = [(free[0], free[-1]), (free[-1 - len(free) // 3], free[len(free) // 2]), (free[len(free) // 4], free[0])]
    build_maze = B.build_maze

    def with_legs(ec, lay=None):
        env, start, goal = build_maze(ec, lay)
        env.legs = legs
        return env, start, goal

    monkeypatch.setattr(B, "build_maze", with_legs)
    cfg = ["env=pointenv", "env.layout=four_rooms", "lowlevel=scripted", "seed=2"]
    run = B.build(compose(cfg))
    assert run.goals == [g for _, g in legs] and run.starts == [None, legs[1][0], legs[2][0]]
    msgs = []
    results = execute(run, msgs.append)
    assert [r.outcome for r in results] == ["reached"] * 3
    assert [(tuple(r.start), tuple(r.goal)) for r in results] == legs
    learned = [tuple(m.cell) for m in msgs if type(m).__name__ == "KnowledgeUpdate"]
    assert len(learned) == len(set(learned))  # the map kept: the last goal walks cells the first learned, none twice
    assert legs[0][0] in learned and legs[2][1] == legs[0][0]
    with pytest.raises(ConfigError, match="leave goals=1"):
        B.build(compose([*cfg, "goals=2"]))


class Corridor:
    """A 3 x 1 corridor whose observation is the agent's cell; ``goal_point`` (the mark of an env
    with a success test of its own, as OGBench's) only where ``own_test``."""

    grid_shape = (1, 3)

    def __init__(self, own_test: bool) -> None:
        if own_test:
            self.goal_point = lambda: np.array([2.9, 0.5])

    def cell_of(self, obs):
        return (int(obs[0]), 0)


class ShortOfTheGoalPoint:
    """Walks a cell a subgoal; the goal's last leg ends ``misses`` times stalled in the goal cell
    (short of the env's goal point) before the env's success."""

    def __init__(self, misses: int) -> None:
        self.misses, self.finals = misses, []

    def execute(self, env, obs, subgoal, knowledge=None, final=False, target=None):
        from ink.lowlevel.monitor import Event, Execution
        from ink.trace.messages import MonitorEvent

        if final:
            self.finals.append(tuple(subgoal))
            if len(self.finals) <= self.misses:
                return np.array(subgoal), Execution(subgoal, [MonitorEvent(Event.STALLED, subgoal)], [], 30)
        return np.array(subgoal), Execution(subgoal, [MonitorEvent(Event.REACHED, subgoal)], [], 10)


@pytest.mark.parametrize("own_test", [True, False])
def test_an_env_with_its_own_success_test_ends_a_goal_only_on_that_success(own_test):
    """OGBench's goal is reached within its goal_tol of its goal point, not on entering the goal
    cell: a last leg that stops in the cell short of it (a bump in the wall beyond, a stall) is
    driven again, without the planner, until the env says success. A grid-style env keeps cell arrival."""
    low = ShortOfTheGoalPoint(misses=2)
    agent = Agent(Corridor(own_test), make_planner("dstar"), low, GridMap.unknown((1, 3)))
    _, result = agent.run_goal(np.array([0]), (2, 0))
    assert result.reached
    if own_test:
        assert low.finals == [(2, 0)] * 3 and result.steps == 4 and result.samples == 10 + 30 + 30 + 10
        assert result.path == [(0, 0), (1, 0), (2, 0), (2, 0), (2, 0)]
    else:
        assert low.finals == [(2, 0)] and result.steps == 2 and result.samples == 10 + 30
    never = Agent(Corridor(True), make_planner("dstar"), ShortOfTheGoalPoint(misses=10 ** 6), GridMap.unknown((1, 3)),
                  step_cap=20)
    assert never.run_goal(np.array([0]), (2, 0))[1].outcome == "step_cap"  # never the env's success: never reached
