import numpy as np
import pytest

from ink.envs.priors import named_belief
from ink.core.grid import FREE, WALL, GridMap
from ink.loop.evaluate import evaluate, run_world
from ink.planners import make_planner


def test_bamcp_reaches_goal_in_open_grid_with_certain_prior():
    walls = np.zeros((5, 5), dtype=bool)
    steps, outcome, _ = run_world(make_planner("bamcp", prior=1.0, simulations=300, seed=0), walls, (0, 0), (4, 4))
    assert outcome == "reached" and steps <= 12


def test_bamcp_is_seeded_and_proposes_neighbours():
    m = GridMap.unknown((10, 10))
    a, b = make_planner("bamcp", simulations=200, seed=3), make_planner("bamcp", simulations=200, seed=3)
    for p in (a, b):
        p.reset(m, (0, 0), (9, 9))
    da, db = a.decide(m, (0, 0)), b.decide(m, (0, 0))
    assert da.subgoal == db.subgoal and da.subgoal in {(0, 1), (1, 0)}


def test_bamcp_is_worse_than_the_structured_optimum_on_wh():
    from ink.planners.exact import ExactSolver

    b = named_belief("h").subset(range(0, 80, 16))
    cstar = ExactSolver(b, (9, 9)).value((0, 0))  # this 5-world subset's own optimum
    ev = evaluate(make_planner("bamcp", prior=0.9, simulations=200, seed=0), b)
    assert ev.mean_steps > cstar + 1.0, (ev.mean_steps, cstar)


def test_a_world_alone_runs_as_within_a_sweep():
    """BAMCP reseeds per episode: a world's run does not depend on the worlds evaluated before it."""
    b = named_belief("v").subset([3, 41, 77])
    ev = evaluate(make_planner("bamcp", prior=0.9, simulations=100, seed=2), b)
    alone = evaluate(make_planner("bamcp", prior=0.9, simulations=100, seed=2), b.subset([2]))
    assert alone.worlds[0].steps == ev.worlds[2].steps


def test_attempt_transitions_succeed_with_the_prior_and_learn_nothing():
    p = make_planner("bamcp", prior=0.6, seed=1, transitions="attempt")
    p.reset(GridMap.unknown((3, 3)), (0, 0), (2, 2))
    world = [-1] * 9
    walls = sum(p._wall(world, 4) for _ in range(20_000))
    assert abs(walls / 20_000 - 0.4) < 0.015  # binomial sd 0.0035
    assert world[4] == -1  # an attempt does not fix the cell for the rest of the simulation
    cell = make_planner("bamcp", prior=0.6, seed=1, transitions="cell")
    cell.reset(GridMap.unknown((3, 3)), (0, 0), (2, 2))
    first = cell._wall(world, 4)
    assert all(cell._wall(world, 4) == first for _ in range(50))  # a sampled wall stays


def test_expected_distances_charge_unknown_cells_one_over_the_prior():
    m = GridMap.unknown((1, 5))
    m.cells[0, 1] = FREE
    p = make_planner("bamcp", prior=0.5, transitions="attempt", rollout="shortest")
    p.reset(m, (0, 0), (4, 0))
    base = [(1 if v == WALL else 0 if v else -1) for v in m.cells.reshape(-1).tolist()]
    # entering (1,0) costs 1 (known free), (2,0), (3,0), (4,0) cost 2 each (unknown, p = 0.5)
    assert p._expected_distances(base)[0] == pytest.approx(1 + 3 * 2)
    m.cells[0, 2] = WALL
    base = [(1 if v == WALL else 0 if v else -1) for v in m.cells.reshape(-1).tolist()]
    assert p._expected_distances(base)[0] == float("inf")


def test_shortest_rollouts_walk_a_shortest_path_when_nothing_is_in_the_way():
    walls = np.zeros((10, 10), dtype=bool)
    steps, outcome, _ = run_world(make_planner("bamcp", prior=0.6, seed=0, rollout="shortest"), walls, (0, 0), (9, 9))
    assert outcome == "reached" and steps == 18


def test_unknown_options_are_refused_by_the_schema():
    from ink.compose import compose
    from ink.config import ConfigError, validate

    for override, key in (("planner.transitions=magic", "planner.transitions"), ("planner.rollout=greedy", "planner.rollout"),
                          ("planner.prior=1.5", "planner.prior"), ("planner.prior=0", "planner.prior")):
        with pytest.raises(ConfigError, match=key):
            validate(compose(["planner=bamcp", override]))
    validate(compose(["planner=bamcp", "planner.prior=0.01"]))


def test_keep_tree_starts_from_the_subtree_of_what_happened():
    m = GridMap.unknown((6, 6))
    p = make_planner("bamcp", simulations=300, seed=0, keep_tree=True)
    p.reset(m, (0, 0), (5, 5))
    d = p.decide(m, (0, 0))
    last, taken = p._next
    child = last.kids[taken][d.subgoal[1] * 6 + d.subgoal[0]]  # the move succeeded
    before = child.visits
    assert before > 0
    m.cells[d.subgoal[1], d.subgoal[0]] = FREE
    p.decide(m, d.subgoal)
    assert p._next[0] is child and child.visits == before + 300  # searched on, not rebuilt


def test_bamcps_rollouts_against_the_true_distances_in_a_known_world():
    """In a fully known world (no cell left to sample): the shortest-path rollout is the BFS
    distance from every cell, the goal in a corner included (cell 0); a random rollout never
    reaches the goal in fewer steps than that distance, and costs 0 from the goal itself."""
    from ink.core.search import UNREACHABLE, distance_field

    rng = np.random.default_rng(4)
    for goal in ((0, 0), (4, 3), (5, 5)):
        walls = rng.random((6, 6)) < 0.2
        walls[goal[1], goal[0]] = False
        field = distance_field(walls, goal)
        world = [1 if w else 0 for w in walls.reshape(-1).tolist()]
        for rollout in ("shortest", "random"):
            p = make_planner("bamcp", rollout=rollout, horizon=200, seed=1)
            p.reset(GridMap.from_walls(walls), (0, 0), goal)
            for v in range(36):
                if walls.reshape(-1)[v]:
                    continue
                d = field.reshape(-1)[v]
                want = float("inf") if d >= UNREACHABLE else float(d)
                if rollout == "shortest":
                    assert p._sampled_distance(v, world[:]) == want, (goal, v)
                else:
                    cost = p._rollout(v, world[:], 0)
                    assert cost >= min(want, 200.0) and (cost == 0.0) == (d == 0), (goal, v, cost, d)


def _reset_on(knowledge: GridMap, start, goal, **options):
    """planner=bamcp with ``options`` on ``knowledge``'s grid, reset for ``start`` -> ``goal``."""
    p = make_planner("bamcp", shape=knowledge.shape, start=start, goal=goal, **options)
    p.reset(knowledge, start, goal)
    return p


def _open(shape) -> GridMap:
    k = GridMap.unknown(shape)
    k.cells[:] = FREE
    return k


def test_a_simulation_costs_at_most_twice_the_horizon():
    """The tree is cut at ``horizon`` steps, where a simulation scores the horizon, and a rollout
    scores at most the horizon: a move's mean cost is at most 2 x horizon, however many
    simulations grow the tree (the goal 18 moves off, horizon 4)."""
    k = GridMap.unknown((10, 10))
    k.set((0, 0), FREE)
    p = _reset_on(k, (0, 0), (9, 9), horizon=4, simulations=4000, rollout="shortest")
    assert 4 < p.decide(k, (0, 0)).expected_cost <= 8


def test_a_new_node_is_valued_by_its_rollout():
    """On a known open 10x10 map with shortest-path rollouts, each new node's value is its exact
    distance to go: the first move's mean cost is near the 18 steps (above it only by exploration),
    not the 2 x horizon of simulations that never roll out."""
    k = _open((10, 10))
    p = _reset_on(k, (0, 0), (9, 9), horizon=50, simulations=100, rollout="shortest")
    assert 18 <= p.decide(k, (0, 0)).expected_cost < 22


def test_a_random_rollout_ends_at_the_goal_on_a_grid_of_more_than_256_cells():
    """A random rollout from the cell beside the goal (20 x 20: cell indices past CPython's cached
    small ints) steps onto it a quarter of the time at once: most of 200 rollouts cost less than the
    horizon (a mutant compared the indices with 'is' and never saw the goal)."""
    p = _reset_on(_open((20, 20)), (0, 0), (19, 19), horizon=30, rollout="random")
    world = [0] * 400
    costs = [p._rollout(18 * 20 + 19, world, 0) for _ in range(200)]  # from (19, 18)
    assert sum(c < 30 for c in costs) > 100 and min(costs) == 1


def test_a_move_into_cell_zero_is_a_move():
    """Beside the corner (0, 0), its one open neighbour: the flat index 0 is a cell, not "off the
    grid" (which successors mark -1); BAMCP steps there rather than saying every move is blocked."""
    k = GridMap.unknown((3, 3))
    k.set((0, 0), FREE)
    k.set((1, 0), FREE)
    k.set((2, 0), WALL)
    k.set((1, 1), WALL)
    p = _reset_on(k, (1, 0), (2, 2), simulations=50)
    assert p.decide(k, (1, 0)).subgoal == (0, 0)


def test_a_worlds_prior_of_another_shape_than_the_map_is_refused():
    from ink.config import planner_conf
    from ink.planners.bamcp import BAMCPPlanner

    belief = named_belief("h")  # 10 x 10
    for shape in ((5, 5), (12, 12), (10, 12)):
        p = BAMCPPlanner(planner_conf("bamcp", transitions="worlds", belief="h"), 0, belief)
        with pytest.raises(ValueError, match="differs from the belief set's"):
            p.reset(GridMap.unknown(shape), (0, 0), (shape[1] - 1, shape[0] - 1))
