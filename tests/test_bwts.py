import numpy as np
import pytest

from ink.core.belief import BeliefSet, one_wall_worlds
from ink.envs.priors import named_belief
from ink.core.search import distance_field
from ink.loop.evaluate import evaluate
from ink.planners.bwts import BWTS
from ink.planners import make_planner
from ink.planners.compiled import compiled
from ink.planners.exact import ExactSolver
from ink.planners.rollouts import simulate, strategy_names


def two_worlds() -> BeliefSet:
    # 3 wide, 2 high; start (0,0), goal (2,0); world A has a wall at (1,0), world B has none.
    a = np.zeros((2, 3), dtype=bool)
    a[0, 1] = True
    return BeliefSet(np.stack([a, np.zeros((2, 3), dtype=bool)]), ("A", "B"))


BACKENDS = ["python", pytest.param("c", marks=pytest.mark.skipif(compiled("_bwts") is None,
                                                                  reason="the compiled BWTS search is not built"))]


@pytest.mark.parametrize("backend", BACKENDS)
def test_chance_and_decision_recursion_by_hand(backend):
    # right first: A bumps (1) then goes round (4), B arrives in 2: chance Q = (4 + 1)/2, decision 1 + 2.5
    b = two_worlds()
    bw = BWTS(b, (2, 0), seed=0, backend=backend)
    root = bw.root((0, 0))
    stats = bw.search(root, 10_000)
    assert stats.complete and root.complete
    right = next(c for c in root.children if c.action == 1)
    assert right.minus.size == 1 and right.plus.size == 1
    assert right.minus.q == 4.0 and right.plus.q == 1.0
    assert right.q == pytest.approx(2.5)
    assert root.q == pytest.approx(3.5) == ExactSolver(b, (2, 0)).value((0, 0))


def test_single_world_gives_the_shortest_path():
    b = named_belief("h").subset([13])
    ev = evaluate(make_planner("bwts", belief=b, iterations=50), b)
    assert ev.worlds[0].steps == distance_field(b.walls[0], (9, 9))[0, 0]


def hv(shape):
    h, w = shape
    goal = (w - 1, h - 1)
    return one_wall_worlds("h", shape, (0, 0), goal).union(one_wall_worlds("v", shape, (0, 0), goal)), goal


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("shape", [(4, 4), (5, 5), (4, 5)])
def test_bwts_reaches_cstar_on_small_grids(shape, backend):
    belief, goal = hv(shape)
    cstar = ExactSolver(belief, goal).value((0, 0))
    ev = evaluate(make_planner("bwts", belief=belief, iterations=3000, seed=1, backend=backend), belief, (0, 0), goal)
    assert ev.all_reached
    assert ev.mean_steps == pytest.approx(cstar)


@pytest.fixture(scope="module")
def hv6():
    belief, goal = hv((6, 6))
    return belief, goal, ExactSolver(belief, goal).value((0, 0))


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_bwts_never_beats_cstar_and_never_loses_to_dstar(seed, backend, hv6):
    belief, goal, cstar = hv6
    ev = evaluate(make_planner("bwts", belief=belief, iterations=300, seed=seed, backend=backend), belief, (0, 0), goal)
    assert ev.all_reached and ev.mean_steps >= cstar - 1e-9
    assert ev.mean_steps <= evaluate(make_planner("dstar"), belief, (0, 0), goal).mean_steps + 1e-9


@pytest.mark.parametrize("backend", BACKENDS)
def test_bwts_on_wh_is_optimal(backend):
    b = named_belief("h")
    ev = evaluate(make_planner("bwts", belief=b, iterations=500, seed=0, backend=backend), b)
    assert ev.mean_steps == pytest.approx(22.5)


def tree_shape(node):
    """A complete tree as nested tuples: (cell, size, q, complete, ((action, q, minus, plus), ...))."""
    kids = tuple(sorted((c.action, c.q, tree_shape(c.minus) if c.minus else None,
                         tree_shape(c.plus) if c.plus else None) for c in node.children))
    return (node.cell, node.size, node.q, node.complete, kids)


@pytest.mark.skipif(compiled("_bwts") is None, reason="the compiled BWTS search is not built")
@pytest.mark.parametrize("case", ["two", "hv3", "hv3x4", "hv4_half", "hv3_x12"])
def test_compiled_search_builds_the_python_tree_when_complete(case):
    # the two searches draw different random numbers, but a complete tree does not depend on them:
    # the same nodes, the same Q everywhere, and the root's Q is C* (an independent solver)
    start = (0, 0)
    if case == "two":
        belief, goal = two_worlds(), (2, 0)
    elif case == "hv3":
        belief, goal = hv((3, 3))
    elif case == "hv3x4":
        belief, goal = hv((3, 4))
    elif case == "hv4_half":
        full, goal = hv((4, 4))
        belief = full.subset(list(range(0, len(full), 2)))
    else:  # 72 worlds (each of hv3's 6 twelve times): belief subsets of two 64-bit words
        one, goal = hv((3, 3))
        belief = BeliefSet(np.concatenate([one.walls] * 12), tuple(f"{k}:{lab}" for k in range(12) for lab in one.labels))
    shapes = []
    for backend in ("python", "c"):
        bw = BWTS(belief, goal, seed=3, backend=backend)
        root = bw.root(start)
        stats = bw.search(root, 200_000)
        assert stats.complete and root.complete
        shapes.append(tree_shape(root))
    assert shapes[0] == shapes[1]
    assert shapes[1][2] == pytest.approx(ExactSolver(belief, goal).value(start))


@pytest.mark.skipif(compiled("_bwts") is None, reason="the compiled BWTS search is not built")
def test_a_compiled_search_is_freed_with_its_planner():
    # InK-BWTS builds a search per generated belief set: none may outlive its planner
    import gc
    import weakref

    belief, goal = hv((5, 5))
    bw = BWTS(belief, goal, seed=0, backend="c")
    bw.search(bw.root((0, 0)), 100)
    ref = weakref.ref(bw)
    del bw
    gc.collect()
    assert ref() is None


@pytest.mark.skipif(compiled("_bwts") is None, reason="the compiled BWTS search is not built")
def test_compiled_clone_is_a_private_copy():
    belief, goal = hv((6, 6))
    bw = BWTS(belief, goal, seed=0, backend="c")
    root = bw.root((0, 0))
    bw.search(root, 200)
    before = tree_shape(root), root.visits
    copy = bw.clone(root)
    assert (tree_shape(copy), copy.visits) == before
    bw.search(copy, 500)
    assert copy.visits == before[1] + 500 and (tree_shape(root), root.visits) == before


def test_goal_left_rollout_is_the_up_first_sweep():
    b = named_belief("h")
    costs = simulate(b.walls, (0, 0), (9, 9))
    row = costs[strategy_names().index("goal/left")]
    openings = np.array([int(lab.split(":")[2]) for lab in b.labels])
    assert np.array_equal(row, 18 + openings)
    assert costs.shape == (10, 80) and (costs >= 18).all()


def test_bad_chance_rule_is_rejected_by_the_schema():
    from ink.compose import compose
    from ink.config import ConfigError, validate

    with pytest.raises(ConfigError, match="planner.chance_rule"):
        validate(compose(["planner=bwts", "planner.chance_rule=greedy"]))


def test_rollout_set_is_configurable():
    b = named_belief("h")
    costs = simulate(b.walls, (0, 0), (9, 9), targets=("goal",), sweeps=("left",))
    assert costs.shape == (1, 80) and costs.mean() == pytest.approx(22.5)
    assert strategy_names(("goal", "top_mid"), ("right",)) == ["goal/right", "top_mid/right"]
    with pytest.raises(ValueError, match="unknown rollout targets"):
        simulate(b.walls, (0, 0), (9, 9), targets=("middle",))
    ev = evaluate(make_planner("bwts", belief=b, iterations=200, rollout_targets=("goal",), rollout_sweeps=("right",)), b)
    assert ev.all_reached and ev.mean_steps >= 22.5


@pytest.mark.skipif(compiled("_rollouts") is None, reason="the compiled rollouts are not built")
@pytest.mark.parametrize("seed", range(4))
def test_compiled_rollouts_equal_the_numpy_reference(seed):
    # random worlds, starts, goals, step caps and strategy subsets: the same costs and the same actions
    rng = np.random.default_rng(seed)
    for _ in range(40):
        h, w = (int(v) for v in rng.integers(3, 12, size=2))
        walls = rng.random((int(rng.integers(1, 15)), h, w)) < rng.uniform(0.0, 0.4)
        start, goal = (int(rng.integers(w)), int(rng.integers(h))), (int(rng.integers(w)), int(rng.integers(h)))
        walls[:, start[1], start[0]] = walls[:, goal[1], goal[0]] = False
        cap = None if rng.random() < 0.7 else int(rng.integers(1, 40))
        targets = ("goal", "left_mid", "right_mid", "bottom_mid", "top_mid") if rng.random() < 0.7 else ("top_mid", "goal")
        sweeps = ("left", "right") if rng.random() < 0.7 else ("right",)
        ref = simulate(walls, start, goal, cap, True, targets, sweeps, backend="numpy")
        fast = simulate(walls, start, goal, cap, True, targets, sweeps, backend="c")
        assert np.array_equal(ref[0], fast[0]) and np.array_equal(ref[1], fast[1])


def test_batched_goal_distances_equal_one_bfs_per_world():
    b = named_belief("hv")
    ref = np.stack([distance_field(w, (9, 9)) for w in b.walls])
    assert np.array_equal(b.goal_distances((9, 9)), ref)


@pytest.mark.parametrize("world", ["h:5:3", "h:6:6", "v:5:5"])
def test_ink_bwts_reuse_keeps_the_belief_set_for_foreseen_walls(world):
    from ink.core.belief import world_from_spec
    from ink.loop.evaluate import run_world
    from ink.planners.bwts_planners import InkBWTSPlanner

    walls = world_from_spec(world)
    runs = {}
    for reuse in (False, True):
        p = make_planner("bwts", iterations=500, rebuild_iterations=200, reuse=reuse)
        assert isinstance(p, InkBWTSPlanner)
        steps, outcome, _ = run_world(p, walls, (0, 0), (9, 9))
        runs[reuse] = (steps, outcome, p.generations)
    assert runs[False][1] == runs[True][1] == "reached"
    # the true wall is one of the generated worlds' lines: with reuse its bumps need no new set
    assert runs[True][2] < runs[False][2]


@pytest.mark.parametrize("pair", [("[10,2]", "[5,2]", 1), ("[2,0]", "[8,8]", 9)])
def test_inkbwts_on_hard_gets_through_76_goals_where_its_strategies_failed(pair):
    """Two runs on Hard that failed: a rollout strategy starts knowing nothing, so its recorded
    actions may bump a wall the map learned goals ago (the planner now skips such a bump: the
    strategy stays put and learns it, as the agent knows it; the first run proposed a known wall
    at its 7th goal); and in a pocket no sweep rule leaves, every strategy is charged the step cap
    in every world, the tree never beats them, and the second run followed one to and fro until
    its 3rd goal's step cap (now a step of the optimistic shortest path, as D* would take)."""
    from ink.build import build
    from ink.compose import compose
    from ink.record import execute

    start, goal, seed = pair
    results = execute(build(compose(["env=pointenv", "env.layout=hard", "planner=bwts", f"env.start={start}",
                                     f"env.goal={goal}", f"seed={seed}", "goals=76", "revisit=true"])), lambda m: None)
    assert [r.outcome for r in results] == ["reached"] * 77


def test_a_bump_that_teaches_another_cell_rebuilds_the_tree_from_the_worlds_the_map_leaves():
    """A continuous body can stay put after a subgoal for a reason the chance node did not model:
    it touched a wall next to its way (OGBench's ant at (5, 1) touched (5, 2) on its way to (4, 1)).
    The tree's "stayed: the target is a wall" child then holds the wrong worlds (here: none of them
    the true one, which had the target free and the touched cell walled); BWTS went on over them
    and proposed the known wall. Now the next decision is over exactly the worlds the map leaves."""
    from ink.core.grid import FREE, WALL, GridMap
    from ink.planners.base import check_decision

    # 3 x 3, start (1, 0), goal (1, 2); world "true": walls (0, 1) and (2, 2); world "other": wall (1, 1)
    true, other = np.zeros((2, 3, 3), dtype=bool)
    true[1, 0] = true[2, 2] = True
    other[1, 1] = True
    belief = BeliefSet(np.stack([true, other]), ("true", "other"))
    planner = make_planner("bwts", belief=belief, iterations=2000, seed=0)
    known = GridMap.unknown((3, 3))
    known.cells[0, 1] = FREE
    planner.reset(known, (1, 0), (1, 2))
    first = planner.decide(known, (1, 0))
    assert first.subgoal == (1, 1)  # up: the goal's column, free in "true", a wall in "other"
    known.cells[1, 0] = WALL  # the body stayed at (1, 0), touching (0, 1), a wall of "true" only
    second = check_decision("bwts", known, (1, 0), planner.decide(known, (1, 0)))
    assert second.belief_size == 1  # "other" has (0, 1) free: only "true" is left
    assert second.subgoal == (1, 1)  # and in "true" the way is up, through (1, 1)


def test_a_wall_touched_on_the_way_to_a_reached_subgoal_drops_the_worlds_it_contradicts():
    """The other half: the body reaches its subgoal and touches a wall beside it on the way; the
    tree's "moved: the target is free" child keeps worlds that have that wall free."""
    from ink.core.grid import FREE, WALL, GridMap
    from ink.planners.base import check_decision

    # 3 wide, 4 high, start (1, 0), goal (1, 3); (1, 1) free in all; "true": walls (0, 1), (1, 2)
    # (the way round is right); "left": walls (2, 1), (1, 2) (round on the left); "open": no wall
    true, left, open_ = np.zeros((3, 4, 3), dtype=bool)
    true[1, 0] = true[2, 1] = True
    left[1, 2] = left[2, 1] = True
    belief = BeliefSet(np.stack([true, left, open_]), ("true", "left", "open"))
    planner = make_planner("bwts", belief=belief, iterations=2000, seed=0)
    known = GridMap.unknown((4, 3))
    known.cells[0, 1] = FREE
    planner.reset(known, (1, 0), (1, 3))
    assert planner.decide(known, (1, 0)).subgoal == (1, 1)
    known.cells[1, 1] = FREE
    known.cells[1, 0] = WALL  # reached (1, 1), touching (0, 1) on the way: only "true" has it
    second = check_decision("bwts", known, (1, 1), planner.decide(known, (1, 1)))
    assert second.belief_size == 1
    assert second.subgoal == (2, 1)


def test_a_stall_teaches_nothing_so_the_next_decision_keeps_every_world():
    """A body that stays put without a bump (a stall, a timeout) has not learned that its target is
    a wall: the tree's "stayed" child, which assumes it, would drop the worlds that have it free."""
    from ink.core.grid import FREE, GridMap

    true, other = np.zeros((2, 3, 3), dtype=bool)
    true[1, 0] = true[2, 2] = True
    other[1, 1] = True
    planner = make_planner("bwts", belief=BeliefSet(np.stack([true, other]), ("true", "other")), iterations=2000, seed=0)
    known = GridMap.unknown((3, 3))
    known.cells[0, 1] = FREE
    planner.reset(known, (1, 0), (1, 2))
    assert planner.decide(known, (1, 0)).subgoal == (1, 1)
    assert planner.decide(known, (1, 0)).belief_size == 2  # stalled at (1, 0), nothing learned


def test_the_optimistic_step_expects_its_paths_length():
    """Where no strategy reaches the goal, BWTS takes a step of the shortest path with unknown cells
    free, as D* would: its expected cost is that path's steps (on an unknown 5x5 map, 8)."""
    from ink.core.grid import FREE, GridMap

    belief = one_wall_worlds("h", (5, 5), (0, 0), (4, 4))
    planner = make_planner("bwts", belief=belief, shape=(5, 5), goal=(4, 4), iterations=50)
    knowledge = GridMap.unknown((5, 5))
    knowledge.set((0, 0), FREE)
    planner.reset(knowledge, (0, 0), (4, 4))
    planner.work = 0  # (decide's count of this decision's iterations)
    d = planner._optimistic_step(knowledge, (0, 0))
    assert len(d.path) == 9 and d.expected_cost == 8 and d.subgoal == d.path[1]


def test_a_strategys_expected_cost_falls_by_one_a_step_while_no_world_is_ruled_out():
    """Following a rollout strategy (the tree given 1 iteration never beats it), a step that rules
    out no world leaves the strategy's mean cost over the possible worlds as it was, one step taken:
    the expected cost falls by exactly 1 (and the first, 27 steps, is no better than C* = 26.906)."""
    from ink.build import build
    from ink.compose import compose
    from ink.record import execute
    from ink.trace import Subgoal

    msgs = []
    execute(build(compose(["planner=bwts", "planner.belief=hv", "env.world=v:4:2", "planner.iterations=1",
                           "planner.rebuild_iterations=1"])), msgs.append)
    steps = [m for m in msgs if isinstance(m, Subgoal)]
    assert all(s.strategy for s in steps) and steps[0].expected_cost >= 26.906
    same = [(a, b) for a, b in zip(steps, steps[1:]) if a.belief_size == b.belief_size]
    assert len(same) >= 5 and all(a.expected_cost - b.expected_cost == pytest.approx(1.0) for a, b in same)


def test_a_complete_tree_is_never_rebuilt():
    """W_hv on 5x5 searched to completion at the start: every decision of every world's run is in
    the tree, so no decision searches again (rebuilds count the decisions that left the tree)."""
    from ink.loop.evaluate import evaluate

    b = one_wall_worlds("h", (5, 5), (0, 0), (4, 4)).union(one_wall_worlds("v", (5, 5), (0, 0), (4, 4)))
    planner = make_planner("bwts", belief=b, shape=(5, 5), goal=(4, 4), iterations=100_000)
    ev = evaluate(planner, b, (0, 0), (4, 4))
    assert len(ev.worlds) == 30 and planner.rebuilds == 0


def test_a_strategy_is_charged_as_failed_past_twice_the_cells_of_a_non_square_grid():
    from ink.planners.rollouts import RolloutTable

    b = one_wall_worlds("h", (3, 5), (0, 0), (4, 2))
    assert RolloutTable(b, (4, 2)).max_steps == 2 * 3 * 5


def test_the_strategies_targets_are_the_midpoints_of_the_grids_four_borders():
    from ink.planners.rollouts import _targets

    h, w = 5, 8
    names = ["goal", "left_mid", "right_mid", "bottom_mid", "top_mid"]
    got = {n: tuple(int(v) for v in c) for n, c in zip(names, _targets((h, w), (7, 4), names))}
    assert got == {"goal": (7, 4), "left_mid": (0, 2), "right_mid": (7, 2), "bottom_mid": (4, 0), "top_mid": (4, 4)}
    assert all(0 <= x < w and 0 <= y < h for x, y in got.values())


def test_ink_bwts_searches_the_provisional_paths_box_grown_by_its_margin():
    """Alg. 2: the belief set is generated in the bounding box of A*'s provisional path on the map,
    grown by ``margin`` cells on every side and clipped to the grid. From (4, 3) to (8, 7) on an
    unknown 10 x 10 map every cell of the path's box is free: the box is [4 - m, 8 + m] x [3 - m, 7 + m]."""
    from ink.core.grid import FREE, GridMap

    p = make_planner("bwts", iterations=50, rebuild_iterations=20, margin=2)
    knowledge = GridMap.unknown((10, 10))
    knowledge.set((4, 3), FREE)
    p.reset(knowledge, (4, 3), (8, 7))
    p.decide(knowledge, (4, 3))
    box = p.box
    assert (box.x0, box.y0, box.x1, box.y1) == (2, 1, 9, 9)
