"""The core's small functions against independent oracles and hand-computed answers (issue #31: the
survivors of ink/core's mutation round). Each test names what it pins."""

from __future__ import annotations

import numpy as np
import pytest

from ink.core.belief import Box
from ink.core.grid import FREE, UNKNOWN, WALL, GridMap, flat_successors, manhattan, step, tie_order
from ink.core.search import UNREACHABLE, astar, distance_field


@pytest.mark.parametrize("shape", [(1, 1), (2, 3), (3, 2), (5, 4)])
def test_flat_successors_agree_with_step_on_every_cell_and_action(shape):
    h, w = shape
    succ = flat_successors(shape)
    assert len(succ) == h * w
    for c, row in enumerate(succ):
        cell = (c % w, c // w)
        for a, s in enumerate(row):
            x, y = step(cell, a)
            assert s == (y * w + x if 0 <= x < w and 0 <= y < h else -1), (shape, cell, a)


def test_manhattan_by_hand():
    assert manhattan((0, 5), (0, 2)) == 3 and manhattan((1, 2), (4, 0)) == 5 and manhattan((3, 3), (3, 3)) == 0
    assert manhattan((4, 0), (1, 2)) == manhattan((1, 2), (4, 0))


def test_tie_orders_parse_and_refuse():
    assert tie_order("URDL") == (0, 1, 2, 3) and tie_order("ldru") == (3, 2, 1, 0)
    for bad in ("URDX", "URD", "UURD"):
        with pytest.raises(ValueError, match="permutation"):
            tie_order(bad)


def test_the_map_counts_its_changes_and_lists_in_bounds_neighbours():
    m = GridMap.unknown((3, 4))
    assert m.version == 0 and m[(0, 0)] == UNKNOWN
    assert m.set((1, 1), FREE) and m.version == 1 and not m.set((1, 1), FREE) and m.version == 1
    assert sorted(n for _, n in m.neighbours((0, 0))) == [(0, 1), (1, 0)]
    assert sorted(m.neighbours((1, 1))) == [(0, (1, 2)), (1, (2, 1)), (2, (1, 0)), (3, (0, 1))]


def test_render_draws_the_top_row_first_with_marks():
    m = GridMap.unknown((2, 3))
    m.set((0, 0), WALL)
    m.set((2, 1), FREE)
    assert m.render() == "??.\n#??"
    assert m.render({(1, 0): "A"}) == "??.\n#A?"


def test_astar_finds_shortest_paths_against_bfs_on_random_maps():
    rng = np.random.default_rng(11)
    for _ in range(300):
        h, w = rng.integers(2, 9, size=2)
        walls = rng.random((h, w)) < 0.3
        start = (int(rng.integers(w)), int(rng.integers(h)))
        goal = (int(rng.integers(w)), int(rng.integers(h)))
        walls[start[1], start[0]] = walls[goal[1], goal[0]] = False
        dist = distance_field(walls, goal)[start[1], start[0]]
        r = astar(~walls, start, goal)
        if dist >= UNREACHABLE:
            assert r.path == []
            continue
        assert r.cost == dist and r.path[0] == start and r.path[-1] == goal
        assert all(manhattan(a, b) == 1 and not walls[b[1], b[0]] for a, b in zip(r.path, r.path[1:]))
        assert 1 <= r.expanded <= h * w


def test_astar_breaks_ties_toward_depth_then_the_given_order():
    # open 3x3: from (0, 0) to (2, 2) under URDL every first move ties; up is generated first and
    # the deeper node wins each tie after that (hand-traced), so the path hugs the left, then the top
    assert astar(np.ones((3, 3), bool), (0, 0), (2, 2)).path == [(0, 0), (0, 1), (0, 2), (1, 2), (2, 2)]
    assert astar(np.ones((3, 3), bool), (0, 0), (2, 2), tie_order("RULD")).path == [(0, 0), (1, 0), (2, 0), (2, 1), (2, 2)]


def test_box_contains_and_maps_cells_by_hand():
    b = Box(2, 3, 5, 7)
    assert b.shape == (5, 4)
    assert b.contains((2, 7)) and b.contains((5, 3))
    assert not any(b.contains(c) for c in ((2, 8), (1, 5), (3, 2), (6, 4)))
    assert b.to_local((4, 5)) == (2, 2) and b.to_global((2, 2)) == (4, 5) and b.to_local((2, 3)) == (0, 0)


def test_a_subgoal_counts_its_samples_as_position_pairs():
    from ink.trace import Subgoal

    m = Subgoal(0, 0, 0, [0, 0], [1, 0], "dstar", 0.0, [1, 0], [], [0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    assert m.samples == 3
