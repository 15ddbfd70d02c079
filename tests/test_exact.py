
import numpy as np
import pytest

from ink.core.belief import BeliefSet, one_wall_worlds
from ink.envs.priors import named_belief
from ink.loop.evaluate import evaluate
from ink.planners import make_planner
from ink.planners.exact import BudgetExceeded, ExactSolver, compiled_available


def hv(shape):
    h, w = shape
    goal = (w - 1, h - 1)
    return one_wall_worlds("h", shape, (0, 0), goal).union(one_wall_worlds("v", shape, (0, 0), goal)), goal


def test_cstar_on_paper_sets_is_22_5():
    for name in ("h", "v"):
        assert ExactSolver(named_belief(name), (9, 9)).value((0, 0)) == pytest.approx(22.5)


@pytest.mark.parametrize("shape", [(5, 5), (6, 4), (4, 7), (7, 6)])
def test_cstar_matches_closed_form_on_other_grids(shape):
    # opposite corners: (H-1)+(W-1) moves plus (k-1)/2 expected bumps for k openings per line
    h, w = shape
    goal = (w - 1, h - 1)
    assert ExactSolver(one_wall_worlds("h", shape, (0, 0), goal), goal).value((0, 0)) == pytest.approx(h + w - 2 + (w - 1) / 2)
    assert ExactSolver(one_wall_worlds("v", shape, (0, 0), goal), goal).value((0, 0)) == pytest.approx(h + w - 2 + (h - 1) / 2)
    # mirrored start and goal give the same optimum
    mirrored = one_wall_worlds("h", shape, (w - 1, 0), (0, h - 1))
    assert ExactSolver(mirrored, (0, h - 1)).value((w - 1, 0)) == pytest.approx(h + w - 2 + (w - 1) / 2)


def value_iteration(belief: BeliefSet, start, goal) -> float:
    """Independent check: enumerate every reachable (cell, belief) and iterate the Bellman equation."""
    h, w = belief.shape
    n = len(belief)
    full = frozenset(range(n))
    dist = belief.goal_distances(goal)
    states, frontier = {(start, full)}, [(start, full)]
    while frontier:
        v, W = frontier.pop()
        if v == goal or len(W) == 1:
            continue
        for dx, dy in ((0, 1), (1, 0), (0, -1), (-1, 0)):
            c = (v[0] + dx, v[1] + dy)
            if not (0 <= c[0] < w and 0 <= c[1] < h):
                continue
            wall = frozenset(i for i in W if belief.walls[i, c[1], c[0]])
            for s in ((v, wall), (c, W - wall)):
                if s[1] and s not in states:
                    states.add(s)
                    frontier.append(s)
    V = {s: 0.0 for s in states}
    for _ in range(500):
        delta = 0.0
        for (v, W) in states:
            if v == goal:
                new = 0.0
            elif len(W) == 1:
                (i,) = W
                new = float(dist[i, v[1], v[0]])
            else:
                new = np.inf
                for dx, dy in ((0, 1), (1, 0), (0, -1), (-1, 0)):
                    c = (v[0] + dx, v[1] + dy)
                    if not (0 <= c[0] < w and 0 <= c[1] < h):
                        continue
                    wall = frozenset(i for i in W if belief.walls[i, c[1], c[0]])
                    q = 1.0
                    if wall:
                        q += len(wall) / len(W) * V[(v, wall)]
                    if W - wall:
                        q += len(W - wall) / len(W) * V[(c, W - wall)]
                    new = min(new, q)
            delta = max(delta, abs(new - V[(v, W)]))
            V[(v, W)] = new
        if delta < 1e-12:
            break
    return V[(start, full)]


def test_exact_matches_value_iteration_on_a_small_mixed_set():
    belief, goal = hv((4, 4))
    assert ExactSolver(belief, goal).value((0, 0)) == pytest.approx(value_iteration(belief, (0, 0), goal))


def test_exact_policy_achieves_cstar():
    belief, goal = hv((5, 5))
    cstar = ExactSolver(belief, goal).value((0, 0))
    ev = evaluate(make_planner("exact", belief=belief), belief, (0, 0), goal)
    assert ev.all_reached and ev.mean_steps == pytest.approx(cstar)


def test_node_budget_fails_clearly():
    belief, goal = hv((6, 6))
    with pytest.raises(BudgetExceeded, match="budget of 50 nodes"):
        ExactSolver(belief, goal, node_budget=50).value((0, 0))


def test_the_python_search_stops_exactly_past_its_node_budget():
    """A budget of exactly the nodes a solve needs is enough; one fewer is not (budgets above 256,
    where Python's small-int cache no longer makes ``is`` look like ``==``)."""
    belief, goal = hv((6, 6))
    free = ExactSolver(belief, goal, backend="python")
    value, needed = free.value((0, 0)), free.nodes
    assert needed > 300
    assert ExactSolver(belief, goal, backend="python", node_budget=needed).value((0, 0)) == value
    short = ExactSolver(belief, goal, backend="python", node_budget=needed - 1)
    with pytest.raises(BudgetExceeded, match=f"budget of {needed - 1} nodes"):
        short.value((0, 0))
    assert short.nodes == needed


# -- the compiled search against the Python one -----------------------------------------------

needs_c = pytest.mark.skipif(not compiled_available(), reason="the compiled exact solver is not built")


@needs_c
def test_the_compiled_search_stops_within_a_few_thousand_nodes_past_its_time_budget():
    """A 1 ms budget on the 10x10 hv set (a 15k-node solve): the clock is read every 2^10 nodes,
    so the search stops at its first reading (it was read every 2^20, never within this solve)."""
    belief, goal = hv((10, 10))
    assert ExactSolver(belief, goal).value((0, 0)) > 0  # unbudgeted, it solves
    timed = ExactSolver(belief, goal, seconds_budget=0.001)
    with pytest.raises(BudgetExceeded, match="budget of 0.001 s"):
        timed.value((0, 0))
    assert timed.backend == "c" and timed.nodes <= 4096
    seen: list[int] = []  # progress is still every 2^20 nodes: none in a 15k-node solve
    ExactSolver(belief, goal, progress=lambda nodes, _entries: seen.append(nodes)).value((0, 0))
    assert seen == []


@needs_c
@pytest.mark.parametrize("n", [4, 5, 6])  # n = 7 (39 s of the Python search): benchmarks/exact_hv.py, both backends
def test_compiled_search_matches_python_on_hv(n):
    belief, goal = hv((n, n))
    fast = ExactSolver(belief, goal, backend="c")
    assert fast.backend == "c" and fast._c.symmetric  # W_hv is closed under the transpose
    assert fast.value((0, 0)) == pytest.approx(ExactSolver(belief, goal, backend="python").value((0, 0)), abs=1e-9)


@needs_c
@pytest.mark.parametrize("start,goal", [((1, 0), (4, 6)), ((5, 6), (2, 0)), ((6, 0), (0, 6)), ((3, 0), (3, 6))])
def test_compiled_search_matches_python_from_other_placements(start, goal):
    # (the 10 x 10 mid placements take the Python search a minute or more: 7 x 7 here)
    belief = named_belief("h", shape=(7, 7), start=start, goal=goal)
    # C* from the start, and from states the policy reaches after a few known cells
    c, py = ExactSolver(belief, goal, backend="c"), ExactSolver(belief, goal, backend="python", node_budget=10**6)
    assert c.value(start) == pytest.approx(py.value(start), abs=1e-9)
    row1 = np.flatnonzero(belief.walls[:, 1, start[0]] == (start[1] == 0))  # bumped into row 1 / 8 above the start
    assert c.value(start, row1) == pytest.approx(py.value(start, row1), abs=1e-9)


@needs_c
@pytest.mark.parametrize("seed", range(6))
def test_compiled_search_matches_value_iteration_on_random_sets(seed):
    # worlds with random walls (no line structure, no symmetry): an independent oracle
    rng = np.random.default_rng(seed)
    shape, start, goal = (4, 4), (0, 0), (3, 3)
    worlds = []
    while len(worlds) < 7:
        w = rng.random(shape) < 0.3
        w[start[1], start[0]] = w[goal[1], goal[0]] = False
        from ink.core.search import UNREACHABLE, distance_field

        if distance_field(w, goal)[start[1], start[0]] < UNREACHABLE:
            worlds.append(w)
    belief = BeliefSet(np.stack(worlds), tuple(f"r{i}" for i in range(len(worlds))))
    solver = ExactSolver(belief, goal, backend="c")
    assert solver.value(start) == pytest.approx(value_iteration(belief, start, goal), abs=1e-9)
    ev = evaluate(make_planner("exact", belief=belief), belief, start, goal)  # acting on its choices costs C* on average
    assert ev.all_reached and ev.mean_steps == pytest.approx(solver.value(start), abs=1e-9)


@needs_c
def test_the_transpose_symmetry_is_not_used_where_weights_break_it_world_by_world():
    """prefer:h:4 on 5x5 W_hv: each h world weighs 4 and its transpose, a v world, 1. The multiset of
    weights is the same under the transpose (as many h worlds as v), the weighting world by world is
    not, so C*_w(v, S) = C*_w(v^T, S^T) does not hold and the symmetry must not be used."""
    from ink.core.weighting import weighting

    belief, goal = hv((5, 5))
    weighted = belief.with_weights(weighting("prefer:h:4", belief.labels, belief.shape))
    python = ExactSolver(weighted, goal, backend="python").value((0, 0))  # no symmetry at all
    for symmetry in (True, False):
        assert ExactSolver(weighted, goal, backend="c", symmetry=symmetry).value((0, 0)) == pytest.approx(python, abs=1e-9)
    assert python == pytest.approx(10.773, abs=1e-3)  # the figure (12.317 with the symmetry misused)


@needs_c
def test_compiled_additions_do_not_change_the_optimum():
    belief, goal = hv((6, 6))
    values = {(s, t, g): ExactSolver(belief, goal, backend="c", symmetry=s, thresholds=t, group_values=g).value((0, 0))
              for s in (False, True) for t in (False, True) for g in (False, True)}
    assert max(values.values()) - min(values.values()) < 1e-9


def test_python_backend_when_asked():
    belief, goal = hv((4, 4))
    solver = ExactSolver(belief, goal, backend="python")
    assert solver.backend == "python" and solver.value((0, 0)) == pytest.approx(8.8125)


def test_the_python_search_reports_progress_every_1024_nodes():
    b, goal = hv((5, 6))
    calls = []
    solver = ExactSolver(b, goal, backend="python", progress=lambda nodes, entries: calls.append(nodes))
    solver.value((0, 0))
    assert solver._nodes > 1024 and calls == [1024 * k for k in range(1, solver._nodes // 1024 + 1)], (solver._nodes, calls[:5])


@pytest.mark.skipif(not compiled_available(), reason="the compiled exact solver is not built")
def test_the_compiled_solver_takes_256_worlds_and_refuses_257():
    """Its bitsets hold 256 worlds: one more is refused (the Python backend takes any number)."""
    rng = np.random.default_rng(0)
    walls = rng.random((257, 6, 6)) < 0.1
    walls[:, 0, 0] = walls[:, 5, 5] = False
    belief = BeliefSet(walls, tuple(f"w{i}" for i in range(257)))
    assert ExactSolver(belief.subset(np.arange(256)), (5, 5), backend="c")._c is not None
    with pytest.raises(ValueError, match="up to 256 worlds"):
        ExactSolver(belief, (5, 5), backend="c")


def test_no_transpose_symmetry_off_a_square_grid():
    """On a 3x5 grid a world's transpose is no world of the set, even where its bytes match one
    (the empty world), so the solver may not use the symmetry; on 5x5 the empty world is its own."""
    from ink.planners.exact import transpose_permutation

    for h, w in ((3, 5), (5, 3)):
        assert transpose_permutation(BeliefSet(np.zeros((1, h, w), dtype=bool), ("empty",)), (1, 1)) is None
    assert transpose_permutation(BeliefSet(np.zeros((1, 5, 5), dtype=bool), ("empty",)), (1, 1)).tolist() == [0]


@pytest.mark.skipif(not compiled_available(), reason="the compiled exact solver is not built")
def test_the_python_solvers_choice_is_a_cell_to_walk_to_and_a_neighbour_to_probe():
    """``choice``: the optimum's first move, a target cell (on the grid) and a neighbour of it to
    step into; the same value as the compiled solver's, from cells other than the start too."""
    for shape in ((4, 4), (5, 5), (4, 6)):
        b, goal = hv(shape)
        h, w = shape
        py, c = ExactSolver(b, goal, backend="python"), ExactSolver(b, goal, backend="c")
        for cell in ((0, 0), (1, 0), (0, 2), (2, 1)):
            idx = np.flatnonzero(~b.walls[:, cell[1], cell[0]])  # the worlds where the agent can be there
            mine, theirs = py.choice(cell, idx), c.choice(cell, idx)
            assert mine.value == pytest.approx(theirs.value, abs=1e-9), (shape, cell)
            if mine.target is not None:
                (tx, ty), (px, py_) = mine.target, mine.probe
                assert 0 <= tx < w and 0 <= ty < h and abs(tx - px) + abs(ty - py_) == 1, (shape, cell, mine)


def test_the_weighted_lower_bound_never_exceeds_the_value():
    """The search prunes on ``bound``: under a weighting it must stay a lower bound of the weighted
    optimum for any subset of worlds (the weighted optimum's own solve, the oracle)."""
    from ink.core.weighting import weigh

    rng = np.random.default_rng(0)
    checked = 0
    for shape in ((4, 4), (5, 5)):
        b, goal = hv(shape)
        for spec in ("doors_high:4", "doors_low:4", "prefer:h:4"):
            weighted = weigh(b, spec)
            solver = ExactSolver(weighted, goal, backend="python")
            for _ in range(10):
                idx = np.sort(rng.choice(len(weighted), size=int(rng.integers(1, len(weighted) + 1)), replace=False))
                if not weighted.walls[idx, 0, 0].any():
                    assert solver.bound(0, idx) <= solver.value((0, 0), idx) + 1e-9, (shape, spec, idx)
                    checked += 1
    assert checked > 40


def test_the_unweighted_bound_is_the_optimum_on_one_wall_families():
    """W_h from the start: the bound (the open-world distance, plus the probes a line's k openings
    cost in expectation, (k - 1) / 2) is exact, as the family's closed form C* = h + w - 2 + (w - 1) / 2 is."""
    for shape in ((3, 5), (3, 7), (5, 5)):
        h, w = shape
        goal = (w - 1, h - 1)
        b = one_wall_worlds("h", shape, (0, 0), goal)
        solver = ExactSolver(b, goal, backend="python")
        idx = np.arange(len(b))
        assert solver.bound(0, idx) == pytest.approx(solver.value((0, 0), idx)) == pytest.approx(h + w - 2 + (w - 1) / 2)


@pytest.mark.skipif(not compiled_available(), reason="the compiled exact solver is not built")
def test_the_compiled_search_reports_progress_when_asked(monkeypatch):
    """The compiled search calls back every 2^10 nodes and ``progress`` is told every
    ``PROGRESS_EVERY`` (2^20: set to 2^10 here, so that a small solve reports)."""
    import ink.planners.exact as exact

    monkeypatch.setattr(exact, "PROGRESS_EVERY", 1024)
    calls = []
    solver = ExactSolver(named_belief("hv"), (9, 9), backend="c", progress=lambda nodes, entries: calls.append(nodes))
    assert solver.value((0, 0)) == pytest.approx(26.90625)
    assert calls and all(n % 1024 == 0 for n in calls), calls[:5]
