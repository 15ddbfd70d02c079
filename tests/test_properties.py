"""Properties as oracles (hypothesis): where a rule holds for every input, the input is drawn, not
chosen. Sight is symmetric and local; the belief-set filters keep exactly the worlds that agree with
the map; D* Lite after any sequence of map updates plans as long a path as a search from scratch;
every trace message survives its MCAP round trip."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ink.core.belief import BeliefSet
from ink.core.grid import FREE, UNKNOWN, WALL, GridMap
from ink.core.search import UNREACHABLE, distance_field
from ink.core.sight import in_sight, swept_cells

SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def grids(draw, max_side: int = 7, values=(UNKNOWN, FREE, WALL)):
    h, w = draw(st.integers(2, max_side)), draw(st.integers(2, max_side))
    cells = draw(st.lists(st.sampled_from(values), min_size=h * w, max_size=h * w))
    return np.array(cells, dtype=np.int8).reshape(h, w)


def cells_of(grid: np.ndarray):
    h, w = grid.shape
    return st.tuples(st.integers(0, w - 1), st.integers(0, h - 1))


# -- sight ---------------------------------------------------------------------------------------


@SETTINGS
@given(st.data())
def test_sight_is_symmetric_and_depends_only_on_the_swept_cells(data):
    grid = data.draw(grids())
    a, b = data.draw(cells_of(grid)), data.draw(cells_of(grid))
    clearance = data.draw(st.sampled_from((0.0, 0.1, 0.3)))
    assert in_sight(grid, a, b, clearance) == in_sight(grid, b, a, clearance)
    swept = swept_cells(a, b, clearance, grid.shape)
    assert a in swept and b in swept and swept[0] == a and swept[-1] == b
    inside = set(swept)
    changed = grid.copy()
    for y in range(grid.shape[0]):
        for x in range(grid.shape[1]):
            if (x, y) not in inside:
                changed[y, x] = data.draw(st.sampled_from((UNKNOWN, FREE, WALL)))
    assert in_sight(changed, a, b, clearance) == in_sight(grid, a, b, clearance), "a cell it does not sweep changes nothing"
    clear = grid.copy()
    for x, y in inside:
        clear[y, x] = FREE
    edge_ok = all(0 <= x < grid.shape[1] and 0 <= y < grid.shape[0] for x, y in inside)
    assert in_sight(clear, a, b, clearance) == edge_ok  # every swept cell free: in sight (unless it leaves the grid)
    if len(inside) > 0:
        x, y = data.draw(st.sampled_from(sorted(inside)))
        blocked = clear.copy()
        blocked[y, x] = data.draw(st.sampled_from((UNKNOWN, WALL)))
        assert not in_sight(blocked, a, b, clearance), "one swept cell not known free blocks the move"


# -- belief-set filters -----------------------------------------------------------------------------


@SETTINGS
@given(st.data())
def test_consistent_with_keeps_exactly_the_worlds_that_agree_with_every_known_cell(data):
    h, w = data.draw(st.integers(2, 5)), data.draw(st.integers(2, 5))
    n = data.draw(st.integers(1, 12))
    walls = np.array(data.draw(st.lists(st.booleans(), min_size=n * h * w, max_size=n * h * w))).reshape(n, h, w)
    belief = BeliefSet(walls, tuple(f"w{i}" for i in range(n)))
    knowledge = GridMap(np.array(data.draw(st.lists(st.sampled_from((UNKNOWN, FREE, WALL)), min_size=h * w,
                                                   max_size=h * w)), dtype=np.int8).reshape(h, w))
    kept = belief.consistent_with(knowledge)
    for i in range(n):  # the oracle: cell by cell
        agrees = all(knowledge.cells[y, x] == UNKNOWN or (knowledge.cells[y, x] == WALL) == walls[i, y, x]
                     for y in range(h) for x in range(w))
        assert kept[i] == agrees
    cell = (data.draw(st.integers(0, w - 1)), data.draw(st.integers(0, h - 1)))
    wall, free = belief.split(cell)
    assert sorted([*wall, *free]) == list(range(n)) and not set(wall) & set(free)
    assert all(walls[i, cell[1], cell[0]] for i in wall) and not any(walls[i, cell[1], cell[0]] for i in free)


# -- map updates: D* Lite's repairs against a search from scratch -----------------------------------


@SETTINGS
@given(st.data())
def test_dstar_after_any_updates_plans_a_shortest_path_on_the_optimistic_map(data):
    from ink.planners import make_planner
    from ink.planners.base import NoPathError

    h, w = data.draw(st.integers(3, 7)), data.draw(st.integers(3, 7))
    start, goal = (0, 0), (w - 1, h - 1)
    knowledge = GridMap.unknown((h, w))
    planner = make_planner("dstar")
    planner.reset(knowledge, start, goal)
    for _ in range(data.draw(st.integers(0, 10))):
        cell = (data.draw(st.integers(0, w - 1)), data.draw(st.integers(0, h - 1)))
        if cell in (start, goal):
            continue
        knowledge.set(cell, data.draw(st.sampled_from((FREE, WALL))) if knowledge[cell] != WALL else WALL)
        shortest = int(distance_field(knowledge.cells == WALL, goal)[start[1], start[0]])  # unknown = free
        try:
            d = planner.decide(knowledge, start)
        except NoPathError:
            assert shortest == UNREACHABLE, "D* found no path where one exists"
            continue
        free = shortest
        assert d.path[0] == start and d.path[-1] == goal
        assert len(d.path) - 1 == free, "D* Lite's repaired path is as short as a search from scratch"
        assert all(knowledge[c] != WALL for c in d.path)
        assert all(abs(p[0] - q[0]) + abs(p[1] - q[1]) == 1 for p, q in zip(d.path, d.path[1:]))


# -- the trace's encode / decode round trip ---------------------------------------------------------

ints = st.integers(0, 10 ** 6)
cell = st.lists(st.integers(0, 100), min_size=2, max_size=2)
floats = st.floats(-1e6, 1e6, allow_nan=False, width=64).map(lambda v: round(v, 5))
words = st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=20)


def messages():
    from ink.trace import EpisodeMsg, KnowledgeUpdate, Subgoal, WorldMsg
    from ink.trace.messages import Event, MonitorEvent

    event = st.builds(MonitorEvent, st.sampled_from(list(Event)), st.tuples(st.integers(0, 50), st.integers(0, 50)))
    return st.one_of(
        st.builds(WorldMsg, ints, words, words, st.lists(words, max_size=3), st.lists(words, max_size=3), floats,
                  st.lists(floats, min_size=2, max_size=2), st.integers(1, 4), cell, cell),
        st.builds(EpisodeMsg, ints, cell, cell, words, ints, samples=ints, seconds=floats, goal_index=ints,
                  grid_shape=st.none() | cell, message=words),
        st.builds(Subgoal, ints, ints, ints, cell, cell, words, floats, cell, st.lists(event, max_size=3),
                  st.lists(floats, max_size=6), belief_size=st.none() | ints, expected_cost=st.none() | floats,
                  work=ints, path=st.none() | st.lists(cell, max_size=4), strategy=st.none() | words,
                  orientation=st.none() | st.lists(floats, max_size=4), joints=st.none() | st.lists(floats, max_size=8),
                  crossed=st.none() | st.lists(cell, max_size=3)),
        st.builds(KnowledgeUpdate, ints, cell, st.sampled_from(("free", "wall"))))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.lists(messages(), min_size=1, max_size=20))
def test_every_message_survives_the_trace_round_trip(tmp_path_factory, msgs):
    from ink.trace import TraceWriter, read_trace

    path = tmp_path_factory.mktemp("rt") / "t.mcap"
    with TraceWriter(path, {"config": {"yaml": "seed: 0"}}) as w:
        for m in msgs:
            w.emit(m)
    trace = read_trace(path)
    assert not trace.warning
    assert [r.message for r in trace.records] == msgs and [r.channel for r in trace.records] == [m.channel for m in msgs]
