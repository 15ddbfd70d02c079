"""Line-of-sight subgoals (planner.subgoals=line_of_sight): the sight test against a brute-force
oracle on random maps, known-free cells only, the clearance margin, the reach limit, a bump on a
straight move, and the rule through the factory, the trace and replay."""

from __future__ import annotations

import numpy as np
import pytest

from ink.core.grid import FREE, UNKNOWN, WALL, GridMap
from ink.core.sight import farthest_in_sight, in_sight, segment_square_distance, swept_cells


def brute_distances(a, b, shape, n=4001):
    """Each cell's distance to the segment between the centres of a and b, from dense samples of it."""
    h, w = shape
    t = np.linspace(0.0, 1.0, n)[:, None]
    pts = (np.array(a) + 0.5) * (1 - t) + (np.array(b) + 0.5) * t
    out = {}
    for y in range(h):
        for x in range(w):
            gap = np.maximum(np.maximum(np.array([x, y]) - pts, pts - np.array([x + 1, y + 1])), 0.0)
            out[(x, y)] = float(np.linalg.norm(gap, axis=1).min())
    return out


@pytest.mark.parametrize("clearance", [0.0, 0.1, 0.35, 0.6])
def test_swept_cells_match_a_brute_force_oracle_on_random_segments(clearance):
    rng = np.random.default_rng(7)
    shape = (7, 9)
    step = 1.0 / 4000 * 12  # the samples' spacing bounds the oracle's error
    for _ in range(40):
        a = (int(rng.integers(9)), int(rng.integers(7)))
        b = (int(rng.integers(9)), int(rng.integers(7)))
        exact = set(swept_cells(a, b, clearance, shape))
        brute = brute_distances(a, b, shape)
        for cell, dist in brute.items():
            if abs(dist - clearance) <= step:
                continue  # on the edge of the margin: the samples cannot tell
            assert (cell in exact) == (dist <= clearance), (a, b, cell, dist)
        lo = np.array(list(brute), dtype=float)
        assert np.allclose(segment_square_distance(np.array(a) + 0.5, np.array(b) + 0.5, lo),
                           [brute[c] for c in brute], atol=step)


def test_in_sight_needs_every_swept_cell_known_free_on_random_maps():
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(80):
        cells = rng.choice([FREE, UNKNOWN, WALL], size=(6, 6), p=[0.8, 0.1, 0.1]).astype(np.int8)
        a, b = (int(rng.integers(6)), int(rng.integers(6))), (int(rng.integers(6)), int(rng.integers(6)))
        clearance = float(rng.choice([0.0, 0.1, 0.3, 0.6]))
        # the oracle over the grid and a ring of cells around it (off the grid: never known free)
        t = np.linspace(0.0, 1.0, 2001)[:, None]
        pts = (np.array(a) + 0.5) * (1 - t) + (np.array(b) + 0.5) * t
        dist = {(x, y): float(np.linalg.norm(np.maximum(np.maximum(np.array([x, y]) - pts, pts - np.array([x + 1, y + 1])),
                                                        0.0), axis=1).min())
                for y in range(-1, 7) for x in range(-1, 7)}
        if any(abs(d - clearance) < 0.01 for d in dist.values()):
            continue  # on the edge of the margin: the samples cannot tell
        swept = [c for c, d in dist.items() if d <= clearance]
        expected = all(0 <= x < 6 and 0 <= y < 6 and cells[y, x] == FREE for x, y in swept)
        assert in_sight(cells, a, b, clearance) == expected, (a, b, clearance)
        checked += 1
    assert checked > 40


def test_an_unknown_cell_on_the_line_blocks_it_and_the_margin_keeps_off_walls():
    cells = np.full((3, 6), FREE, dtype=np.int8)
    assert in_sight(cells, (0, 1), (5, 1), 0.4)
    cells[1, 3] = UNKNOWN  # on the line
    assert not in_sight(cells, (0, 1), (5, 1), 0.0)
    cells[1, 3] = FREE
    cells[0, 2] = WALL  # beside the line, 0.5 cells from it
    assert in_sight(cells, (0, 1), (5, 1), 0.4) and not in_sight(cells, (0, 1), (5, 1), 0.6)
    # a diagonal through a grid corner sweeps both cells beside the corner: no corner is cut
    cells = np.full((2, 2), FREE, dtype=np.int8)
    cells[1, 0] = WALL
    assert not in_sight(cells, (0, 0), (1, 1), 0.0) and set(swept_cells((0, 0), (1, 1), 0.0, (2, 2))) == {
        (0, 0), (1, 0), (0, 1), (1, 1)}


def test_farthest_in_sight_keeps_to_the_reach_and_the_path():
    cells = np.full((3, 8), FREE, dtype=np.int8)
    path = [(x, 1) for x in range(8)]
    assert farthest_in_sight(cells, path, reach=2.5, clearance=0.1) == 2
    assert farthest_in_sight(cells, path, reach=100, clearance=0.1) == 7
    cells[1, 5] = UNKNOWN
    assert farthest_in_sight(cells, path, reach=100, clearance=0.1) == 4, "never through an unknown cell"
    assert farthest_in_sight(cells, [(0, 1), (1, 1)], 100, 0.1) == 1 and farthest_in_sight(cells, [(0, 1)], 5, 0) == 0
    # an L-shaped path: the corner is cut when the cells inside it are known free
    cells = np.full((4, 4), FREE, dtype=np.int8)
    path = [(0, 0), (1, 0), (2, 0), (2, 1), (2, 2)]
    assert farthest_in_sight(cells, path, reach=3, clearance=0.1) == 4
    cells[1, 1] = WALL
    assert farthest_in_sight(cells, path, reach=3, clearance=0.1) == 2, "the wall inside the corner stops the cut"


def test_a_bump_on_a_straight_move_updates_the_wall_it_touched():
    from ink.envs.layouts import parse_layout
    from ink.envs.pointenv import PointEnv
    from ink.lowlevel.continuous import MonitoredExecutor, ScriptedController
    from ink.lowlevel.monitor import observations
    from ink.planners import make_planner
    from ink.planners.subgoals import LineOfSight

    layout = parse_layout("######\n......\n######\n")
    known = GridMap.unknown(layout.walls.shape)
    for x in range(6):
        known.set((x, 1), FREE)  # the corridor is known free; its walls are not known
    planner = LineOfSight(make_planner("dstar"), reach=4.0, clearance=0.1)
    planner.reset(known, (0, 1), (5, 1))
    d = planner.decide(known, (0, 1))
    assert d.subgoal == (4, 1) and d.crossed == [(0, 1), (1, 1), (2, 1), (3, 1), (4, 1)]
    bumped = []
    for seed in range(30):
        env = PointEnv(layout, resize=2, noise=0.6, substeps=10)
        obs, _ = env.reset(seed=seed, options={"start": (0, 1), "goal": (5, 1)})
        ex_obs, ex = MonitoredExecutor(ScriptedController(), 0.25, 30, 200, 0.02).execute(env, obs, d.subgoal, known)
        bumps = [e.cell for e in ex.events if e.kind == "bump"]
        if bumps:
            learned = dict(observations(ex))
            for cell in bumps:
                assert layout.walls[cell[1], cell[0]], "a bump names a true wall"
                assert cell[1] in (0, 2) and 0 <= cell[0] <= 4, "beside the straight move, not its subgoal"
                assert learned[cell] == WALL
            bumped.append(seed)
    assert bumped, "the noisy point bumped a side wall on some seed"


def test_the_rule_through_the_factory_the_trace_and_replay(tmp_path):
    from ink.build import build
    from ink.compose import compose
    from ink.config import ConfigError
    from ink.record import record
    from ink.trace import Subgoal, read_trace
    from replay import compare as C
    from replay import report as R
    from replay.rebuild import load

    with pytest.raises(ConfigError, match="grid's low level moves one cell"):
        build(compose(["planner.subgoals=line_of_sight"]))
    run = build(compose(["env=pointenv", "planner.subgoals=line_of_sight"]))
    assert run.planner.reach == 2.5, "the SAC checkpoint's trained distance, in knowledge cells"
    run = build(compose(["env=pointenv", "env.resolution=2", "lowlevel=scripted", "planner.subgoals=line_of_sight"]))
    assert run.planner.reach == 6.0, "lowlevel.reach 3 maze cells at resolution 2"
    path = tmp_path / "t.mcap"
    record(compose(["env=pointenv", "env.layout=four_rooms", "lowlevel=scripted", "goals=20", "revisit=true",
                    "planner.subgoals=line_of_sight"]), path)
    subgoals = [r.message for r in read_trace(path).records if isinstance(r.message, Subgoal)]
    skipping = [m for m in subgoals if m.crossed]
    assert skipping and all(abs(m.cell[0] - m.from_cell[0]) + abs(m.cell[1] - m.from_cell[1]) > 1 for m in skipping)
    assert all(m.crossed[0] == m.from_cell and m.crossed[-1] == m.cell for m in skipping)
    rec = load(path)
    rows = C.closed_loop(rec, "dstar", ["planner.subgoals=cell"])
    again = C.closed_loop(rec, "dstar", [])  # the recorded planner with its recorded rule
    assert all(r.outcome == "reached" for r in rows + again)
    assert sum(r.steps for r in again) < sum(r.steps for r in rows), "straight moves take fewer high-level steps"
    # the same planner with another rule is a candidate of its own, paired against the recording
    paired = R.paired(C.recorded_rows(rec) + rows + again)
    # (the symbolic closed loop of a continuous run has no samples: steps only)
    assert [(p["planner"], p["metric"]) for p in paired] == [("dstar[subgoals=cell]", "steps")]
    assert paired[0]["relative"] > 0, "the cell rule takes more high-level steps than the recorded straight moves"


def _corridor():
    """A known-free 6-cell corridor and line of sight over D* Lite (reach 3) from (0, 0) to (5, 0)."""
    from ink.planners import make_planner
    from ink.planners.subgoals import LineOfSight

    known = GridMap.unknown((1, 6))
    for x in range(6):
        known.set((x, 0), FREE)
    planner = LineOfSight(make_planner("dstar"), reach=3.0, clearance=0.1)
    planner.reset(known, (0, 0), (5, 0))
    return known, planner


def test_a_straight_move_that_does_not_arrive_is_followed_by_one_cell():
    from ink.planners.base import Executed

    known, planner = _corridor()
    assert planner.decide(known, (0, 0)).subgoal == (3, 0)
    planner.observe(Executed((3, 0), (1, 0), ("stall",)))  # the low level stalled at (1, 0) ...
    assert planner.decide(known, (1, 0)).subgoal == (2, 0) and planner.fell_back == 1  # ... so the next cell
    planner.observe(Executed((2, 0), (2, 0), ("reached",)))
    assert planner.decide(known, (2, 0)).subgoal == (5, 0) and planner.skipped == 2  # then straight moves again
    planner.observe(Executed((5, 0), (5, 0), ("reached",)))
    planner.reset(known, (5, 0), (0, 0))
    assert planner.decide(known, (5, 0)).subgoal == (2, 0) and planner.fell_back == 1  # told it arrived: no fallback


@pytest.mark.parametrize("clearance", [0.0, 0.1, 0.35, 0.6])
def test_swept_cells_come_in_the_order_the_move_passes_them(clearance):
    """The order (what a straight move's ``crossed`` cells record): by the projection of each cell's
    centre on the move, computed here from the nearest point of the segment's line; cells level
    along it, nearest the line first."""
    rng = np.random.default_rng(3)
    for _ in range(100):
        a = (int(rng.integers(9)), int(rng.integers(7)))
        b = (int(rng.integers(9)), int(rng.integers(7)))
        cells = swept_cells(a, b, clearance, (7, 9))
        p, q = np.array(a) + 0.5, np.array(b) + 0.5
        d = q - p
        n = float(np.hypot(*d)) or 1.0
        keys = []
        for x, y in cells:
            c = np.array([x + 0.5, y + 0.5])
            t = float(np.dot(c - p, d)) / n  # the centre's position along the move
            off = abs(float(d[0] * (c - p)[1] - d[1] * (c - p)[0])) / n  # its distance from the move's line
            keys.append((round(t, 6), round(off, 6)))
        assert keys == sorted(keys), (a, b, cells)


def test_a_straight_move_that_did_not_arrive_is_not_tried_again_from_the_same_cell():
    """A stall teaches the map nothing, so without memory the same straight move would be chosen
    again each time the agent is back in that cell (PointMaze gr_medium: 360 subgoals, a step cap)."""
    from ink.planners.base import Executed

    known, planner = _corridor()
    assert planner.decide(known, (0, 0)).subgoal == (3, 0)
    planner.observe(Executed((3, 0), (0, 0), ("stall",)))  # stalled where it started
    assert planner.decide(known, (0, 0)).subgoal == (1, 0)  # the next cell after a miss ...
    planner.observe(Executed((1, 0), (0, 0), ("stall",)))  # ... and pushed back again
    assert planner.decide(known, (0, 0)).subgoal == (1, 0), "not the straight move that failed from here"
    planner.observe(Executed((1, 0), (1, 0), ("reached",)))
    assert planner.decide(known, (1, 0)).subgoal == (4, 0), "from another cell straight moves go on"
    planner.reset(known, (0, 0), (5, 0))  # a new goal forgets
    assert planner.decide(known, (0, 0)).subgoal == (3, 0)
