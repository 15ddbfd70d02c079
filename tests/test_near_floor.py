"""The subgoal levers of issue #36: points of the path's polyline (planner.subgoals=polyline), any
shortest path (shortest), the straight move planned in the floor's metric (geodesic), the hand-over of a subgoal on the way (env.executor.handover), and the
checkpoint's final evaluation out to its reach."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from ink.core.grid import FREE, UNKNOWN, WALL, GridMap
from ink.core.search import distance_field
from ink.core.chebyshev import chebyshev_field
from ink.core.sight import (cell_at, farthest_in_sight, farthest_on_geodesic, farthest_on_shortest,
                            farthest_point_in_sight, in_sight, point_in_sight)


def test_the_polyline_point_is_the_farthest_of_the_next_leg_in_reach_and_sight():
    cells = np.full((3, 8), FREE, dtype=np.int8)
    path = [(x, 1) for x in range(8)]
    i, q = farthest_point_in_sight(cells, path, reach=2.5, clearance=0.1)
    # cell 2 is 2 cells away; on the leg to cell 3 the reach allows half of it, short of the edge: 3/8
    assert i == 2 and np.allclose(q, (2.875, 1.5)) and cell_at(path, i, q) == (2, 1)
    assert farthest_point_in_sight(cells, path, reach=100, clearance=0.1) == (7, None), "the path's end: no leg beyond"
    # an L-shaped path with a wall inside its corner: the leg up from the corner cell is seen only part way
    cells = np.full((4, 4), FREE, dtype=np.int8)
    cells[1, 1] = WALL
    path = [(0, 0), (1, 0), (2, 0), (2, 1), (2, 2)]
    i, q = farthest_point_in_sight(cells, path, reach=3, clearance=0.1)
    assert i == 2 and np.allclose(q, (2.5, 0.875)), q
    assert point_in_sight(cells, (0, 0), q, 0.1) and not point_in_sight(cells, (0, 0), (2.5, 1.125), 0.1)
    assert cell_at(path, i, q) == (2, 0)


def _dstar_path(cells, start, goal):
    from ink.planners import make_planner

    known = GridMap(cells.copy())
    p = make_planner("dstar")
    p.reset(known, start, goal)
    return p.decide(known, start).path


def _random_tasks(seed, n, p):
    """Of ``n`` random 7 x 7 maps (free, unknown, wall with probabilities ``p``), each with two free
    cells, those whose cells are joined with unknown cells passable: ``(cells, start, goal, D* Lite's
    path)``."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        cells = rng.choice([FREE, UNKNOWN, WALL], size=(7, 7), p=p).astype(np.int8)
        free = [(int(x), int(y)) for y, x in zip(*np.nonzero(cells == FREE))]
        s, g = (free[k] for k in rng.choice(len(free), 2, replace=False))
        if distance_field(cells == WALL, g)[s[1], s[0]] < 10**6:
            yield cells, s, g, _dstar_path(cells, s, g)


def test_the_shortest_rule_on_random_maps_keeps_to_a_shortest_path_in_sight_and_reach():
    """Oracle: BFS from both ends. The subgoal lies on some shortest path of the optimistic map
    (unknown passable), known free, in sight and in reach, and is never less far along than the
    planned path's farthest cell in sight."""
    checked = 0
    for cells, s, g, path in _random_tasks(5, 150, [0.75, 0.1, 0.15]):
        walls = cells == WALL
        found = farthest_on_shortest(cells, path, reach=2.5, clearance=0.1)
        if found is None:
            continue
        cell, point = found
        ds, dg = distance_field(walls, s), distance_field(walls, g)
        assert ds[cell[1], cell[0]] + dg[cell[1], cell[0]] == len(path) - 1, "on a shortest path"
        assert cells[cell[1], cell[0]] == FREE
        if point is None:
            assert in_sight(cells, s, cell, 0.1) and np.hypot(cell[0] - s[0], cell[1] - s[1]) <= 2.5 + 1e-9
        else:
            assert point_in_sight(cells, s, point, 0.1) and np.hypot(*(point - np.array(s) - 0.5)) <= 2.5 + 1e-9
            assert cell[0] <= point[0] <= cell[0] + 1 and cell[1] <= point[1] <= cell[1] + 1, "the point is in its cell"
        i = farthest_in_sight(cells, path, 2.5, 0.1)
        assert dg[cell[1], cell[0]] <= dg[path[i][1], path[i][0]], "at least as far along as the planned path allows"
        checked += 1
    assert checked > 30


def test_the_shortest_rule_takes_the_straightest_of_equal_paths_and_leaves_other_paths_alone():
    cells = np.full((5, 5), FREE, dtype=np.int8)
    path = [(0, 0), (0, 1), (0, 2), (0, 3), (1, 3), (2, 3), (3, 3)]  # up first, then right: an L
    assert farthest_in_sight(cells, path, 2.5, 0.1) == 2  # along the L: two cells up
    cell, point = farthest_on_shortest(cells, path, reach=2.5, clearance=0.1)
    # cells 3 steps from the goal within 2.5: (2, 1) and (1, 2); then 3/8 of the leg on toward (2, 2)
    assert cell == (2, 1) and np.allclose(point, (2.5, 1.875))
    # reach 3: (3, 0) is the farthest in a straight line but (2, 2) the farthest along (4 of 6 steps)
    cell, point = farthest_on_shortest(cells, path, reach=3.0, clearance=0.1)
    assert cell == (2, 2) and tuple(point) in {(2.625, 2.5), (2.5, 2.625)}  # 1/8 of either leg on
    detour = [(0, 0), (1, 0), (1, 1), (0, 1), (0, 2), (0, 3), (1, 3), (2, 3), (3, 3)]  # not a shortest path
    assert farthest_on_shortest(cells, detour, 2.5, 0.1) is None


def _linf(a, b) -> float:
    return float(np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float)).max())


def test_the_geodesic_move_in_an_empty_room_lies_on_a_geodesic_and_goes_as_far_as_the_reach_allows():
    """Known answer: in an empty room the Chebyshev geodesic is the straight L-infinity distance, so
    the point is on one when the move plus the rest is that distance; and the longest move of a
    point off the cells' edges within 2.5 cells is 2.25 (2.5 is on an edge)."""
    cells = np.full((4, 6), FREE, dtype=np.int8)
    path = [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0), (5, 0), (5, 1), (5, 2), (5, 3)]  # D*'s kind: an L
    cell, point = farthest_on_geodesic(cells, path, reach=2.5, clearance=0.1)
    origin, goal = np.array([0.5, 0.5]), np.array([5.5, 3.5])
    assert _linf(origin, point) + _linf(point, goal) == pytest.approx(_linf(origin, goal)), "on a geodesic"
    assert _linf(origin, point) == pytest.approx(2.25) and np.hypot(*(point - origin)) <= 2.5
    assert cell == (int(point[0]), int(point[1])) and point_in_sight(cells, (0, 0), point, 0.1)
    # the polyline rule cuts the L: its point, on the bottom row, leaves more of the way to go
    i, q = farthest_point_in_sight(cells, path, 2.5, 0.1)
    poly = path[i] if q is None else q
    assert _linf(origin, poly) + _linf(poly, goal) >= _linf(origin, point) + _linf(point, goal)
    assert _linf(point, goal) < _linf(poly, goal)


def test_the_geodesic_rule_goes_round_a_wall_in_sight_and_never_wastes_a_move_on_random_known_maps():
    """On random fully known maps: the point is in sight, in reach, in a cell nearer the goal on the
    4-connected map, and its move plus the geodesic on (the floor's lattice, tested in test_floor)
    is never less than the geodesic from the agent, nor more than that of the cell line of sight
    picks on the planned path (when that cell is one of the rule's candidates)."""
    checked = 0
    for cells, s, g, path in _random_tasks(7, 200, [0.8, 0.0, 0.2]):
        walls = cells == WALL
        dg = distance_field(walls, g)
        found = farthest_on_geodesic(cells, path, reach=2.5, clearance=0.1)
        if found is None:
            continue
        cell, point = found
        field = chebyshev_field(walls, 1, (g[0] + 0.5, g[1] + 0.5), 4)
        rest = lambda q: field[int(round(q[1] * 4)), int(round(q[0] * 4))]  # noqa: E731
        origin = np.array(s) + 0.5
        assert point_in_sight(cells, s, point, 0.1) and np.hypot(*(point - origin)) <= 2.5 + 1e-9
        assert cell == (int(point[0]), int(point[1])) and dg[cell[1], cell[0]] < dg[s[1], s[0]]
        cost = _linf(origin, point) + rest(point)
        assert cost >= rest(origin) - 1e-9, "no move beats the geodesic"
        c = path[farthest_in_sight(cells, path, 2.5, 0.1)]
        centre = np.array(c) + 0.5
        if rest(centre) <= rest(origin) - 1.0:  # line of sight's cell is one of the rule's candidates
            assert cost <= _linf(origin, centre) + rest(centre) + 1e-9
        checked += 1
    assert checked > 40


def test_the_geodesic_rule_leaves_a_way_unknown_cells_might_shorten_and_a_path_that_is_not_shortest():
    cells = np.full((4, 6), FREE, dtype=np.int8)
    path = [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0), (5, 0), (5, 1), (5, 2), (5, 3)]
    assert farthest_on_geodesic(cells, path, 2.5, 0.1) is not None
    cells[1:3, 1:5] = UNKNOWN  # the diagonal runs through unknown cells, maybe free: go by the plan
    assert farthest_on_geodesic(cells, path, 2.5, 0.1) is None
    cells[1:3, 1:5] = WALL  # known walls: the geodesic round them is the known one
    assert farthest_on_geodesic(cells, path, 2.5, 0.1) is not None
    detour = [(0, 0), (0, 1), (1, 1), (1, 0), *path[1:]]  # not a shortest path (BWTS probing for a wall)
    assert farthest_on_geodesic(np.full((4, 6), FREE, dtype=np.int8), detour, 2.5, 0.1) is None


def test_the_geodesic_rule_cannot_send_the_agent_to_and_fro():
    """A run on Hard that failed: from one cell the geodesic went down round a wall, from the cell
    it led to the planned path went back up, and so on until the step cap (its 4th goal). Every
    straight move now lands in a cell nearer the goal on the planner's map."""
    from ink.build import build
    from ink.compose import compose
    from ink.record import execute

    results = execute(build(compose(["env=pointenv", "env.layout=hard", "planner=dstar", "env.start=[10,2]",
                                     "env.goal=[5,2]", "seed=1", "goals=76", "revisit=true",
                                     "planner.subgoals=geodesic"])), lambda m: None)
    assert [r.outcome for r in results] == ["reached"] * 77


def test_a_polyline_target_is_driven_to_recorded_and_replayed(tmp_path):
    from ink.compose import compose
    from ink.record import record
    from ink.trace import Subgoal, read_trace
    from replay import compare as C
    from replay.rebuild import load

    path = tmp_path / "t.mcap"
    record(compose(["env=pointenv", "env.layout=four_rooms", "lowlevel=scripted", "env.noise=0.0", "goals=12",
                    "revisit=true", "planner.subgoals=polyline", "env.executor.handover=0"]), path)
    subgoals = [r.message for r in read_trace(path).records if isinstance(r.message, Subgoal)]
    aimed = [m for m in subgoals if m.target is not None]
    assert aimed, "some subgoal is a point of a leg"
    for m in aimed:
        x, y = m.target
        assert m.cell[0] <= x <= m.cell[0] + 1 and m.cell[1] <= y <= m.cell[1] + 1, "the point lies in its cell"
        if m.events[-1].kind == "reached":  # ends in its cell, within lowlevel.radius (0.25 cells = 0.5) of the point
            end = np.array(m.positions[-2:])
            assert np.linalg.norm(end - 2 * np.array(m.target)) <= 0.5 + 1e-6 and m.end_cell == m.cell
    rows = C.closed_loop(load(path), "dstar", [])  # replay re-plans with the recorded rule
    assert all(r.outcome == "reached" for r in rows)


def _executor(handover, gain=1.0):
    from ink.lowlevel.continuous import MonitoredExecutor, ScriptedController

    return MonitoredExecutor(ScriptedController(gain), 0.25, 30, 200, 0.02, handover)


def test_a_subgoal_on_the_way_is_handed_over_early_and_the_goal_is_not():
    from ink.envs.layouts import parse_layout
    from ink.envs.pointenv import PointEnv

    env = PointEnv(parse_layout("........\n"), resize=2, noise=0.0, substeps=10)
    samples = {}
    for handover, final in ((0.0, False), (0.45, False), (0.45, True)):
        obs, _ = env.reset(seed=0, options={"start": (0, 0), "goal": (7, 0)})
        # gain 0.5: 1 a step until 2 units short, then half the distance: 2 -> 1 -> 0.5 -> 0.25
        obs, ex = _executor(handover, gain=0.5).execute(env, obs, (5, 0), None, final=final)
        assert ex.events[-1].kind == "reached" and ex.cell == (5, 0), "reached, inside the subgoal's cell"
        samples[(handover, final)] = (ex.samples, round(abs(obs[0] - 11.0), 6))
    assert samples[(0.0, False)] == (11, 0.25), "within lowlevel.radius (0.25 cells: 0.5 units, 0.5 itself missed by rounding)"
    assert samples[(0.45, False)] == (10, 0.5), "on the way: within the hand-over (0.45 cells: 0.9 units), a step sooner"
    assert samples[(0.45, True)] == (11, 0.25), "the goal is not handed over"


def test_a_point_target_is_reached_only_inside_its_cell():
    """A point near its cell's edge: the radius around it reaches into the next cell, where the
    agent coming from that side would stop without the in-cell rule."""
    from ink.envs.layouts import parse_layout
    from ink.envs.pointenv import PointEnv

    env = PointEnv(parse_layout("........\n"), resize=2, noise=0.0, substeps=10)
    obs, _ = env.reset(seed=0, options={"start": (7, 0), "goal": (0, 0)})
    obs, ex = _executor(0.0).execute(env, obs, (5, 0), None, target=(5.875, 0.5))  # world (11.75, 1), from x = 15
    assert ex.events[-1].kind == "reached" and ex.cell == (5, 0)
    assert obs[0] < 12.0 and abs(obs[0] - 11.75) <= 0.5, "not at x = 12 (cell 6), 0.25 from the point"


def test_a_hand_over_past_the_cells_edge_is_a_one_line_error():
    import subprocess
    import sys

    res = subprocess.run([sys.executable, "-m", "ink.run", "env=pointenv", "env.executor.handover=0.5"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.startswith("error: env.executor.handover: must be >= 0 and < 0.5 cells")


def test_the_final_evaluation_goes_out_to_the_trained_reach():
    from ink.lowlevel.train import final_distances

    assert final_distances(2.5) == [0.5, 1.0, 1.5, 2.0, 2.5]
    assert final_distances(6) == [0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0]
    assert final_distances(1.0) == [0.5, 1.0]


def test_the_shipped_reach_6_checkpoint_records_its_reach_and_is_line_of_sights_reach():
    import json
    from pathlib import Path

    from ink.build import build
    from ink.compose import compose

    meta = json.loads((Path(__file__).parents[1] / "ink/lowlevel/checkpoints/pointenv_reach6.json").read_text())
    assert meta["train"]["max_goal_end"] == 6.0 and meta["success_at_distance_cells"]["6.0"] >= 0.95
    run = build(compose(["env=pointenv", "lowlevel.checkpoint=pointenv_reach6", "planner.subgoals=polyline"]))
    assert run.planner.reach == 6.0


@pytest.mark.parametrize("planner", ["dstar", "astar", "fullgraph", "bwts"])
def test_the_point_envs_default_to_polyline_subgoals_handed_over_and_the_grid_and_ant_to_cells(planner):
    """The default since #36 (better than line of sight on every maze measured): on the point env and
    PointMaze, polyline subgoals handed over at 0.45 cells; the grid and the ant keep the cell rule
    and stop at each subgoal; planner.subgoals on the command line still wins."""
    from ink.build import build
    from ink.compose import compose
    from ink.planners.subgoals import LineOfSight

    for env, rule, handover in (("pointenv", "polyline", 0.45), ("pointmaze", "polyline", 0.45), ("antmaze", "cell", 0.0)):
        cfg = compose([f"planner={planner}", f"env={env}"])
        assert (cfg.planner.subgoals, cfg.env.executor.handover) == (rule, handover), env
    assert compose([f"planner={planner}"]).planner.subgoals == "cell", "the grid"
    assert compose([f"planner={planner}", "env=pointenv", "planner.subgoals=cell"]).planner.subgoals == "cell"
    run = build(compose([f"planner={planner}", "env=pointenv"]))
    assert isinstance(run.planner, LineOfSight) and run.planner.rule == "polyline"
    assert run.lowlevel.handover == 0.45


def test_a_bad_env_subgoals_is_a_one_line_error():
    import subprocess
    import sys

    res = subprocess.run([sys.executable, "-m", "ink.run", "env=pointenv", "env.subgoals=diagonal"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    first = res.stderr.splitlines()[0]  # the planner's option, read from env.subgoals, is checked first
    assert first == ("error: planner.subgoals: use cell, line_of_sight, polyline, shortest, geodesic, got 'diagonal' "
                     "(its default is the env's env.subgoals)")


def test_a_config_recorded_before_the_point_env_defaults_changed_reads_as_it_ran():
    """A trace recorded before #36 has no env.executor.handover (nor env.subgoals): it ran with no
    hand-over and must replay so, not with today's 0.45; a config that has them keeps them."""
    from omegaconf import OmegaConf

    from ink.compose import compose, typed_config

    now = OmegaConf.create(OmegaConf.to_yaml(compose(["env=pointenv"]), resolve=True))  # as a trace records it
    assert typed_config(now).env.executor.handover == 0.45 and typed_config(now).env.subgoals == "polyline"
    old = copy.deepcopy(now)
    del old.env.executor["handover"]
    del old.env["subgoals"]
    old.planner.subgoals = "cell"
    rc = typed_config(old)
    assert (rc.env.executor.handover, rc.env.subgoals, rc.planner.subgoals) == (0.0, "cell", "cell")
    grid = OmegaConf.create(OmegaConf.to_yaml(compose([]), resolve=True))
    assert "subgoals" not in typed_config(grid).env.__dataclass_fields__, "the grid's schema has no such option"
