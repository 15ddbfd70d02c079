import numpy as np
import pytest

from ink.core.grid import WALL, GridMap
from ink.core.search import astar
from ink.planners import make_planner


def astar_cost(m: GridMap, start, goal) -> float:
    return astar(m.cells != WALL, start, goal).cost


@pytest.mark.parametrize("seed", range(12))
def test_dstar_cost_matches_fresh_astar_after_discoveries(seed):
    rng = np.random.default_rng(seed)
    h, w = 12, 15
    m = GridMap.unknown((h, w))
    start, goal = (0, 0), (w - 1, h - 1)
    d = make_planner("dstar")
    d.reset(m, start, goal)
    cell = start
    for _ in range(40):
        c = (int(rng.integers(w)), int(rng.integers(h)))
        if c in (cell, goal):
            continue
        m.set(c, WALL)
        expected = astar_cost(m, cell, goal)
        if expected == float("inf"):
            break
        d.decide(m, cell)
        assert d.path_cost() == expected
        # move along D*'s choice sometimes, so that km and the moving start are exercised
        if rng.random() < 0.5:
            cell = d.next_cell(cell)
            d.decide(m, cell)
            assert d.path_cost() == astar_cost(m, cell, goal)


def test_dstar_does_less_work_than_replanning_on_a_long_corridor():
    # A 3 x 40 corridor; walls are discovered one by one near the agent as it walks.
    h, w = 3, 40
    m = GridMap.unknown((h, w))
    start, goal = (0, 1), (w - 1, 1)
    d, a = make_planner("dstar"), make_planner("astar")
    d.reset(m, start, goal)
    a.reset(m, start, goal)
    d_work, a_work = d.expanded, 0
    cell = start
    for x in range(2, w - 2, 3):
        m.set((x, 0 if x % 2 else 2), WALL)
        dd = d.decide(m, cell)
        ad = a.decide(m, cell)
        d_work += dd.work
        a_work += ad.work
        assert dd.expected_cost == ad.expected_cost and len(dd.path) == len(ad.path)
        cell = dd.subgoal
    assert d_work < a_work, (d_work, a_work)


def test_a_path_planner_asked_at_its_goal_stays_there():
    """A*, D* Lite and the full graph (its exploration over) asked to decide on the goal cell: a path
    of that one cell, the goal proposed again at cost 0 (not an index past the path's end)."""
    from ink.core.grid import GridMap
    from ink.planners import make_planner

    for name, options in (("astar", {}), ("dstar", {}), ("fullgraph", {"explore_budget": 0})):
        planner = make_planner(name, shape=(4, 4), start=(0, 0), goal=(3, 3), **options)
        knowledge = GridMap.unknown((4, 4))
        planner.reset(knowledge, (0, 0), (3, 3))
        d = planner.decide(knowledge, (3, 3))
        assert d.subgoal == (3, 3) and d.expected_cost == 0 and d.path == [(3, 3)], (name, d)


def test_dstar_lites_heuristic_focuses_its_first_search_on_the_way():
    """Start and goal 19 cells apart on one row of an open 20 x 20 map: the search from the goal,
    ordered by g + Manhattan distance to the start, takes only the 20 cells of that row; a search
    blind to the start (or against it) takes most of the map."""
    from ink.core.grid import GridMap
    from ink.planners import make_planner

    planner = make_planner("dstar", shape=(20, 20), start=(0, 10), goal=(19, 10))
    knowledge = GridMap.unknown((20, 20))
    planner.reset(knowledge, (0, 10), (19, 10))
    d = planner.decide(knowledge, (0, 10))
    assert d.expected_cost == 19 and d.work == 20
