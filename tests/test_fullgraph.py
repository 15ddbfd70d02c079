"""The non-InK protocol: the whole graph is learned before the first goal, then shortest paths."""

import numpy as np
import pytest

from ink.build import build
from ink.compose import compose
from ink.core.grid import UNKNOWN
from ink.core.search import UNREACHABLE, distance_field
from ink.record import execute
from ink.trace import Subgoal


def test_fullgraph_learns_every_reachable_cell_first_then_walks_shortest_paths():
    run = build(compose(["planner=fullgraph", "env.world=h:3:5", "goals=4"]))
    msgs = []
    results = execute(run, msgs.append)
    assert [r.outcome for r in results] == ["reached"] * 4
    explore = [m for m in msgs if isinstance(m, Subgoal) and m.strategy == "explore"]
    assert explore and all(m.goal_index == 0 for m in explore), "phase 1 happens within the first goal"
    # after phase 1 every cell is known (the map rebuilt from the updates): the learned walls are the true ones
    from ink.core.grid import FREE, WALL, GridMap

    learned = GridMap.unknown(run.env.grid_shape)
    for m in msgs:
        if type(m).__name__ == "KnowledgeUpdate":
            learned.set(tuple(m.cell), FREE if m.value == "free" else WALL)
    assert not (learned.cells == UNKNOWN).any()
    assert np.array_equal(learned.cells == WALL, run.env.walls)
    # later goals: the shortest path in the true world, no bump
    for r in results[1:]:
        d = distance_field(run.env.walls, r.goal)[r.start[1], r.start[0]]
        assert d < UNREACHABLE and r.steps == d == r.samples


def test_explore_budget_stops_phase_1():
    run = build(compose(["planner=fullgraph", "planner.explore_budget=5", "env.world=h:3:5"]))
    msgs = []
    (r,) = execute(run, msgs.append)
    assert r.reached and sum(isinstance(m, Subgoal) and m.strategy == "explore" for m in msgs) == 5



def test_an_exploration_decisions_work_is_the_cells_its_search_took_from_the_queue():
    """A 4x1 corridor, the agent at (0, 0), (1, 0) known free, (2, 0) unknown, the goal at (3, 0):
    the breadth-first search takes (0, 0), then (1, 0), whose edge to (2, 0) is untried: 2 cells."""
    from ink.config import planner_conf
    from ink.core.grid import FREE, GridMap
    from ink.planners.fullgraph import FullGraphPlanner

    planner = FullGraphPlanner(planner_conf("fullgraph"))
    knowledge = GridMap.unknown((1, 4))
    knowledge.set((0, 0), FREE)
    knowledge.set((1, 0), FREE)
    planner.reset(knowledge, (0, 0), (3, 0))
    d = planner.decide(knowledge, (0, 0))
    assert d.subgoal == (1, 0) and d.strategy == "explore" and d.work == 2

def test_w3_prior_is_the_three_mazes_on_one_grid_and_bwts_uses_it(tmp_path):
    from ink.envs.priors import named_belief
    from ink.envs.layouts import load_layout

    b = named_belief("w3")
    assert len(b) == 3 and b.shape == (12, 12) and list(b.labels) == ["four_rooms@12", "medium@12", "hard@12"]
    medium = load_layout("medium")
    assert np.array_equal(b.walls[1][:12, :12], np.kron(medium.walls, np.ones((2, 2), dtype=bool)))
    assert b.walls[0][11].all() and b.walls[0][:, 11].all(), "11 x 11 mazes are padded with a wall row and column"
    run = build(compose(["planner=bwts", "planner.belief=w3", "env=pointenv", "env.layout=medium@12",
                         "env.start=[9,0]", "env.goal=[0,10]", "lowlevel=scripted"]))
    (r,) = execute(run, lambda m: None)
    assert r.reached and len(run.planner.belief) == 3


def test_a_prior_file_is_a_list_of_layouts(tmp_path):
    from ink.envs.priors import named_belief
    from ink.envs.layouts import LayoutError

    f = tmp_path / "prior.txt"
    f.write_text("# name: open\n...\n...\n...\n---\n# name: blocked middle\n...\n.#.\n...\n")
    b = named_belief(str(f))
    assert list(b.labels) == ["open", "blocked middle"] and b.walls.sum() == 1
    f.write_text("...\n---\n....\n")
    import pytest

    with pytest.raises(LayoutError, match="different shapes"):
        named_belief(str(f))


def test_w_hv_on_a_maze_restarts_from_the_family_at_every_wall():
    run = build(compose(["planner=bwts", "planner.belief=hv", "env=pointenv", "env.layout=u", "env.start=[0,0]",
                         "env.goal=[0,2]", "lowlevel=scripted"]))
    msgs = []
    (r,) = execute(run, msgs.append)
    bumps = sum(e.kind == "bump" for m in msgs if isinstance(m, Subgoal) for e in m.events)
    assert r.reached and bumps >= 1
    assert run.planner.restarts == 1 + bumps, "the U's inner wall is none of W_hv's worlds: a restart at the start and at each new wall"



@pytest.mark.parametrize("layout", ["four_rooms", "gr_large"])  # 11 x 11, and 7 rows of 10
def test_w_hv_restarts_over_both_families_and_w_h_or_w_v_over_its_own(layout):
    """At a decision the restarted belief set is the family's worlds laid over the known walls that
    the map allows (no known-free cell walled, the start and the goal open and connected) plus "no
    wall beyond the known ones": W_hv's is W_h's and W_v's together. At the first decision, and
    after a wall and some free cells were learned. The goal (3, 1) is off the diagonal, so a world
    walling (1, 1) or (1, 3) is not one walling it."""
    from ink.core.belief import line_world
    from ink.core.grid import FREE, WALL, GridMap

    def learned(shape, walls=(), free=()):
        knowledge = GridMap.unknown(shape)
        for c in ((0, 0), *free):
            knowledge.set(c, FREE)
        for c in walls:
            knowledge.set(c, WALL)
        return knowledge

    maps = [dict(), dict(walls=[(5, 3)], free=[(1, 0), (2, 0), (2, 1)])]
    for known in maps:
        sizes = {}
        for prior in ("h", "v", "hv"):
            run = build(compose(["planner=bwts", f"planner.belief={prior}", "env=pointenv", f"env.layout={layout}",
                                 "env.start=[0,0]", "env.goal=[3,1]", "lowlevel=scripted"]))
            knowledge = learned(run.env.grid_shape, **known)
            run.planner.reset(knowledge, (0, 0), (3, 1))
            sizes[prior] = run.planner.decide(knowledge, (0, 0)).belief_size
            worlds = run.planner.inner.inner.belief.walls  # (the subgoal rule's wrapper, the restarting planner, BWTS)
            assert len(worlds) == sizes[prior] and not worlds[:, 0, 0].any() and not worlds[:, 1, 3].any(), prior
        assert sizes["h"] > 1 and sizes["v"] > 1 and sizes["hv"] - 1 == (sizes["h"] - 1) + (sizes["v"] - 1), sizes
        # the family's own worlds (built here, not by the planner's loop) over the known walls, filtered
        h, w = run.env.grid_shape
        wall, free = knowledge.cells == WALL, knowledge.cells == FREE
        for prior in ("h", "v"):
            lines, openings = (h, w) if prior == "h" else (w, h)
            family = [line_world((h, w), prior, line, at) | wall for line in range(1, lines - 1) for at in range(openings)]
            kept = [x for x in family if not (x & free).any() and not x[1, 3] and distance_field(x, (3, 1))[0, 0] < UNREACHABLE]
            assert sizes[prior] == 1 + len(kept), (known, prior, sizes[prior], len(kept))


def test_after_exploration_the_path_keeps_to_the_learned_graph_and_its_goal():
    """Exploration over (a budget of 0), the path runs over the cells learned free and the goal (kept
    unknown for last), not through the unknown cells of a shorter way."""
    from ink.config import planner_conf
    from ink.core.grid import FREE, GridMap
    from ink.planners.fullgraph import FullGraphPlanner

    planner = FullGraphPlanner(planner_conf("fullgraph", explore_budget=0))
    knowledge = GridMap.unknown((3, 3))
    for c in ((0, 0), (0, 1), (0, 2), (1, 2), (2, 2), (2, 1)):  # a U around (1, 0), (1, 1), (2, 0); the goal (2, 0)
        knowledge.set(c, FREE)
    planner.reset(knowledge, (0, 0), (2, 0))
    d = planner.decide(knowledge, (0, 0))
    assert d.path == [(0, 0), (0, 1), (0, 2), (1, 2), (2, 2), (2, 1), (2, 0)] and d.expected_cost == 6
