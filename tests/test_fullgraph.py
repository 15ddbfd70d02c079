"""The non-InK protocol: the whole graph is learned before the first goal, then shortest paths."""

import numpy as np

from ink.build import build, compose
from ink.grid import UNKNOWN
from ink.run import execute
from ink.search import UNREACHABLE, distance_field
from ink.trace import Subgoal


def test_fullgraph_learns_every_reachable_cell_first_then_walks_shortest_paths():
    run = build(compose(["planner=fullgraph", "env.world=h:3:5", "goals=4"]))
    msgs = []
    results = execute(run, msgs.append)
    assert [r.outcome for r in results] == ["reached"] * 4
    explore = [m for m in msgs if isinstance(m, Subgoal) and m.strategy == "explore"]
    assert explore and all(m.goal_index == 0 for m in explore), "phase 1 happens within the first goal"
    # after phase 1 every cell is known: the true walls are exactly the learned ones
    knowledge = run.agent().knowledge  # a fresh map; rebuild the learned one from the updates instead
    from ink.grid import FREE, WALL, GridMap

    learned = GridMap.unknown(run.env.grid_shape)
    for m in msgs:
        if type(m).__name__ == "KnowledgeUpdate":
            learned.set(tuple(m.cell), FREE if m.value == "free" else WALL)
    assert not (learned.cells == UNKNOWN).any() and knowledge is not learned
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
