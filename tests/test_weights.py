"""Weighted worlds (issue #37): prior weights on a belief set's worlds, the weighted optimum C*_w
(checked against a brute-force Bellman fixpoint over every (cell, consistent set) on small sets),
BWTS and BAMCP over weighted sets, and uniform weights leaving every planner as it was."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from ink.core.belief import BeliefSet, one_wall_worlds, world_weights
from ink.core.search import UNREACHABLE, distance_fields
from ink.core.weighting import WeightingError, weighting
from ink.envs.layouts import LayoutError
from ink.envs.priors import named_belief, prior_file
from ink.planners.compiled import compiled
from ink.planners.exact import ExactSolver


# -- the oracle ---------------------------------------------------------------------------------

def brute_force(walls: np.ndarray, probs: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> float:
    """C*_w by value iteration over every state (cell, set of worlds consistent with what was
    seen): each of the 4 moves costs 1 and, per world of the set, either enters the cell or bumps
    (the set splits by which); no macro moves, no bound, no memo of the solver's. ``probs``: the
    worlds' prior probabilities."""
    n, h, w = walls.shape
    moves = ((0, 1), (1, 0), (0, -1), (-1, 0))
    states, frontier = {}, [((start[0], start[1]), frozenset(range(n)))]
    while frontier:  # every reachable state and its outcomes
        s = frontier.pop()
        if s in states:
            continue
        (x, y), worlds = s
        outs = []
        if (x, y) != goal:
            for dx, dy in moves:
                nx, ny = x + dx, y + dy
                if not (0 <= nx < w and 0 <= ny < h):
                    outs.append([(1.0, s)])
                    continue
                wall = frozenset(i for i in worlds if walls[i, ny, nx])
                free = worlds - wall
                mass = sum(probs[i] for i in worlds)
                outs.append([(sum(probs[i] for i in part) / mass, nxt) for part, nxt in
                             ((wall, ((x, y), wall)), (free, ((nx, ny), free))) if part])
        states[s] = outs
        frontier += [nxt for out in outs for _, nxt in out]
    value = {s: 0.0 for s in states}
    for _ in range(10_000):
        new = {s: 0.0 if not outs else min(1.0 + sum(p * value[t] for p, t in out) for out in outs)
               for s, outs in states.items()}
        if max(abs(new[s] - value[s]) for s in states) < 1e-11:
            break
        value = new
    return value[((start[0], start[1]), frozenset(range(n)))]


def random_set(rng: np.random.Generator, n: int, shape=(4, 4), start=(0, 0), goal=(3, 3)) -> np.ndarray:
    """n distinct worlds with random walls, each joining start and goal."""
    worlds: list[np.ndarray] = []
    while len(worlds) < n:
        w = rng.random(shape) < 0.3
        w[start[1], start[0]] = w[goal[1], goal[0]] = False
        if distance_fields(w[None], goal)[0, start[1], start[0]] < UNREACHABLE and not any((w == o).all() for o in worlds):
            worlds.append(w)
    return np.stack(worlds)


@pytest.mark.parametrize("seed", range(6))
def test_the_weighted_optimum_is_the_brute_force_one(seed):
    rng = np.random.default_rng(seed)
    n = 2 + seed % 5  # 2 to 6 worlds
    walls = random_set(rng, n)
    weights = rng.uniform(0.1, 5.0, n)
    belief = BeliefSet(walls, tuple(f"w{i}" for i in range(n)), weights=weights)
    want = brute_force(walls, belief.probabilities, (0, 0), (3, 3))
    backends = ["python"] + (["c"] if compiled("_exact") is not None else [])
    for backend in backends:
        assert ExactSolver(belief, (3, 3), backend=backend).value((0, 0)) == pytest.approx(want, abs=1e-9), backend
    uniform = brute_force(walls, np.full(n, 1.0 / n), (0, 0), (3, 3))
    assert ExactSolver(belief.with_weights(None), (3, 3)).value((0, 0)) == pytest.approx(uniform, abs=1e-9)


def test_the_weighted_optimum_on_line_worlds_matches_brute_force_and_both_backends():
    """Line-wall groups exercise the bound's bump term and the compiled group values."""
    b = named_belief("h", shape=(5, 5), start=(0, 0), goal=(4, 4))
    b = b.subset(np.arange(6))  # h:1:0 .. h:1:4 and h:2:0: two groups
    b = b.with_weights([5, 1, 1, 3, 1, 2])
    want = brute_force(b.walls, b.probabilities, (0, 0), (4, 4))
    assert ExactSolver(b, (4, 4), backend="python").value((0, 0)) == pytest.approx(want, abs=1e-9)
    if compiled("_exact") is not None:
        assert ExactSolver(b, (4, 4), backend="c").value((0, 0)) == pytest.approx(want, abs=1e-9)


@pytest.mark.parametrize("backend", ["python", "c"])
def test_bwts_complete_tree_is_the_weighted_optimum(backend):
    from ink.planners.bwts import BWTS

    if backend == "c" and compiled("_bwts") is None:
        pytest.skip("the compiled BWTS search is not built")
    rng = np.random.default_rng(11)
    for n in (3, 5):
        walls = random_set(rng, n)
        belief = BeliefSet(walls, tuple(f"w{i}" for i in range(n)), weights=rng.uniform(0.1, 5.0, n))
        search = BWTS(belief, (3, 3), seed=0, backend=backend)
        root = search.root((0, 0))
        assert search.search(root, 200_000).complete
        assert root.q == pytest.approx(brute_force(walls, belief.probabilities, (0, 0), (3, 3)), abs=1e-9)


# -- weights: input and normalisation ------------------------------------------------------------

def test_weights_are_normalised_and_uniform_ones_are_no_weights():
    assert world_weights([2, 2, 2], 3) is None
    assert np.allclose(world_weights([1, 3], 2), [0.5, 1.5])
    b = BeliefSet(np.zeros((4, 2, 2), bool), ("a", "b", "c", "d"), weights=[4, 1, 1, 2])
    assert np.allclose(b.probabilities, [0.5, 0.125, 0.125, 0.25]) and b.weighted
    sub = b.subset([1, 3])  # the worlds left weigh as the prior conditioned on them
    assert np.allclose(sub.probabilities, [1 / 3, 2 / 3])
    assert b.subset([1, 2]).weights is None, "equal weights left: uniform"
    both = b.union(BeliefSet(np.zeros((1, 2, 2), bool), ("e",)))
    assert np.allclose(both.probabilities, np.array([4, 1, 1, 2, 2]) / 10), "each part's weights kept, mean 1 each"
    assert np.allclose(b.mean(np.array([1.0, 2, 3, 4])), 0.5 * 1 + 0.125 * 2 + 0.125 * 3 + 0.25 * 4)


@pytest.mark.parametrize("weights, message", [
    ([1, -1], "finite numbers >= 0, got -1.0"), ([1, float("nan")], "finite numbers >= 0, got nan"),
    ([0, 0], "all zero"), ([1, 2, 3], "3 weights for 2 worlds"),
])
def test_bad_weights_are_one_line_errors(weights, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(")) as exc:
        BeliefSet(np.zeros((2, 2, 2), bool), ("a", "b"), weights=weights)
    assert "\n" not in str(exc.value)


def test_a_prior_file_weighs_its_worlds_by_weight_lines(tmp_path):
    path = tmp_path / "p.txt"
    path.write_text("# name: left\n# weight: 3\n...\n#..\n---\n# name: right\n...\n..#\n---\n# weight: 0\n...\n.#.\n")
    b = prior_file(path)
    assert list(b.labels) == ["left", "right", "p:2"] and np.allclose(b.probabilities, [0.75, 0.25, 0.0])
    assert len(b.possible()) == 2 and list(b.possible().labels) == ["left", "right"]
    path.write_text("# weight: heavy\n...\n---\n...\n")
    with pytest.raises(LayoutError, match=r"world 0 \('p:0'\) has weight 'heavy'; give a number >= 0"):
        prior_file(path)
    path.write_text("# weight: 0\n...\n---\n# weight: 0\n...\n")
    with pytest.raises(LayoutError, match="all zero"):
        prior_file(path)


def test_the_weighting_rules_give_their_documented_weights():
    labels = ["h:1:0", "h:1:3", "h:1:9", "v:4:0", "v:4:4", "known", "LARGE_MAZE", "LARGE_MAZE flipped lr", "U_MAZE"]
    # per line, from F at index 0 to 1 at the line's end on the grid (index 9 on 10 x 10); other worlds 1
    # (v:4:4 is 1 + 3 x 5/9 although no opening past 4 is in the set: the weight is the world's own)
    assert np.allclose(weighting("doors_low:4", labels, (10, 10)), [4, 3, 1, 4, 1 + 3 * 5 / 9, 1, 1, 1, 1])
    assert np.allclose(weighting("doors_high:4", labels, (10, 10)), [1, 2, 4, 1, 1 + 3 * 4 / 9, 1, 1, 1, 1])
    # a v line runs along the rows: on 10 rows x 5 columns opening 4 is 4/9 along it, an h line's 4 its end
    assert np.allclose(weighting("doors_high:4", ["v:2:4", "h:2:4"], (10, 5)), [1 + 3 * 4 / 9, 4])
    assert np.allclose(weighting("prefer:LARGE:5", labels, (10, 10)), [1, 1, 1, 1, 1, 1, 5, 5, 1])
    assert np.allclose(weighting("standard:2", labels, (10, 10))[6:], [2, 1, 2])
    assert np.allclose(weighting("uniform", labels, (10, 10)), 1)
    for bad, message in (("doors_low", "the factor '' is not a number"), ("doors_low:-2", "must be a finite number > 0"),
                         ("doors_low:0", "must be a finite number > 0"), ("doors_high:0.0", "must be a finite number > 0"),
                         ("standard:0", "must be a finite number > 0"), ("prefer:LARGE:0", "must be a finite number > 0"),
                         ("tilt:3", "not understood"), ("zebra", "not understood"), ("prefer:4", "give prefer:PREFIX:F")):
        with pytest.raises(WeightingError, match=message):
            weighting(bad, labels, (10, 10))
    with pytest.raises(WeightingError, match="no world's label starts with 'MEDIUM'"):
        weighting("prefer:MEDIUM:2", labels, (10, 10))
    # the message shows the first four labels, and says when there are more
    with pytest.raises(WeightingError, match=r"\(labels: h:1:0, h:1:3, h:1:9, v:4:0, \.\.\.\)"):
        weighting("prefer:MEDIUM:2", labels, (10, 10))
    with pytest.raises(WeightingError, match=r"\(labels: h:1:0, h:1:3, h:1:9, v:4:0\)$"):
        weighting("prefer:MEDIUM:2", labels[:4], (10, 10))
    with pytest.raises(WeightingError, match=r"v:4:0, \.\.\.\)$"):  # five labels: one more than shown
        weighting("prefer:MEDIUM:2", labels[:5], (10, 10))
    # lines of two cells ramp from F to 1 too; a line of one cell has one opening and weighs 1,
    # and the worlds after it are weighed all the same
    assert np.allclose(weighting("doors_high:4", ["v:3:1", "v:3:0", "h:0:9"], (2, 10)), [4, 1, 4])
    assert np.allclose(weighting("doors_high:4", ["v:2:0", "h:0:4", "h:0:0"], (1, 5)), [1, 4, 1])


@pytest.mark.parametrize("spec", ["doors_low:4", "doors_high:4", "doors_low:0.25"])
def test_a_filtered_sets_weights_are_the_familys_prior_conditioned_on_the_map(spec):
    """The probabilities of the worlds a map leaves (here line 5's openings 0-5: the map knows
    6-9 are walls) are the whole family's, restricted to them and renormalised: P(w | map) = P(w) /
    P(map) for every w consistent with it. The family is all of W_h's openings, where the rule sees
    every opening of every line."""
    family = one_wall_worlds("h")
    p_family = family.with_weights(weighting(spec, family.labels, family.shape)).probabilities
    left = [i for i, lab in enumerate(family.labels) if lab.startswith("h:5:") and int(lab.split(":")[2]) <= 5]
    sub = family.subset(np.array(left))
    p_sub = sub.with_weights(weighting(spec, sub.labels, sub.shape)).probabilities
    assert np.allclose(p_sub, p_family[left] / p_family[left].sum())
    if spec == "doors_low:4":  # the figures: [4, 3.67, 3.33, 3.0, 2.67, 2.33] (before: 4 ... 1.0)
        assert np.allclose(weighting(spec, sub.labels, sub.shape), [4, 11 / 3, 10 / 3, 3, 8 / 3, 7 / 3])


# -- planners over weighted sets -----------------------------------------------------------------

def _policy_cost(planner: str, family: str, extra: list[str], probs: np.ndarray | None = None) -> float:
    """The planner's expected steps over the family's worlds under ``probs`` (uniform: None), each
    world run as ``python -m ink.run planner=P planner.belief=FAMILY env.world=WORLD`` runs it."""
    from ink.build import build_planner
    from ink.compose import compose
    from ink.config import validate
    from ink.loop.evaluate import evaluate

    belief = named_belief(family)
    rc = validate(compose([f"planner={planner}", f"planner.belief={family}", "seed=0", *extra]))
    ev = evaluate(build_planner(rc.planner, "grid", belief.shape, (0, 0), (9, 9), 0), belief)
    return float(ev.steps @ (np.full(len(belief), 1 / len(belief)) if probs is None else probs))


def test_weighted_bwts_is_near_the_weighted_optimum_and_beats_uniform_bwts_where_the_skew_matters():
    belief = named_belief("hv")
    probs = belief.with_weights(weighting("doors_low:4", belief.labels, belief.shape)).probabilities
    optimum = ExactSolver(belief.with_weights(probs), (9, 9)).value((0, 0))
    weighted = _policy_cost("bwts", "hv", ["planner.weights=doors_low:4"], probs)
    uniform = _policy_cost("bwts", "hv", [], probs)
    assert optimum <= weighted + 1e-9 <= 1.02 * optimum + 1e-9, "within 2% of C*_w, never below it"
    assert weighted < uniform, "knowing the skew helps on W_hv"
    assert _policy_cost("exact", "hv", ["planner.weights=doors_low:4"], probs) == pytest.approx(optimum, abs=1e-6)


def test_uniform_weights_change_no_planner():
    for planner, extra in (("bwts", []), ("exact", [])):
        assert _policy_cost(planner, "h", extra) == _policy_cost(planner, "h", [*extra, "planner.weights=uniform"])


def test_bamcp_over_a_weighted_set_samples_its_worlds_and_reaches_the_goal():
    cost = _policy_cost("bamcp", "h", ["planner.transitions=worlds", "planner.weights=doors_low:4",
                                       "planner.rollout=shortest", "planner.simulations=100"])
    assert 18 <= cost < 40


def test_weights_options_are_one_line_errors(tmp_path):
    for args, message in (
        (["planner=bwts", "planner.belief=h", "planner.weights=tilt:2"], "error: planner.weights: weights 'tilt:2' not understood"),
        (["planner=bamcp", "planner.transitions=worlds"], "error: planner.belief: transitions=worlds samples the worlds"),
        (["planner=bamcp", "planner.belief=h"], "error: planner.belief: transitions=worlds samples the worlds"),
    ):
        res = subprocess.run([sys.executable, "-m", "ink.run", *args, f"logs_dir={tmp_path}"], capture_output=True,
                             text=True, timeout=120)
        assert res.returncode == 2 and "Traceback" not in res.stderr and res.stderr.startswith(message), res.stderr


def test_a_trace_records_the_weights_it_ran_with(tmp_path):
    import json

    from ink.compose import compose
    from ink.record import record
    from ink.trace import read_trace

    path = tmp_path / "t.mcap"
    prior = tmp_path / "p.txt"
    prior.write_text("".join(f"# weight: {w}\n" + "\n".join("".join("#" if (x == 4 and y != o) else "." for x in range(10))
                                                              for y in range(9, -1, -1)) + "\n---\n"
                             for w, o in ((3, 2), (1, 7))))
    record(compose(["planner=bwts", f"planner.belief={prior}", "env.world=v:4:7"]), path)
    meta = read_trace(path).metadata
    assert json.loads(meta["prior"]["probabilities"]) == [0.75, 0.25] and meta["prior"]["worlds"] == "2"
    assert f"belief: {prior}" in meta["config"]["yaml"] and "weights: null" in meta["config"]["yaml"]


def test_a_nodes_rollout_value_is_the_weighted_mean_of_the_best_strategy():
    """Eq. 4 under weights: min over strategies of sum_w p_w cost_w, not the plain mean."""
    from ink.planners.rollouts import RolloutTable, simulate

    belief = named_belief("h").subset([0, 45, 79])  # doors far apart: the strategies' costs differ per world
    weighted = belief.with_weights([8, 1, 1])
    costs = simulate(belief.walls, (0, 0), (9, 9))
    p = np.array([0.8, 0.1, 0.1])
    assert RolloutTable(weighted, (9, 9)).value(0, np.arange(3)) == pytest.approx(float((costs @ p).min()))
    assert RolloutTable(belief, (9, 9)).value(0, np.arange(3)) == pytest.approx(float(costs.mean(1).min()))
    assert float((costs @ p).min()) != pytest.approx(float(costs.mean(1).min())), "the weights change the value here"


def test_replay_compare_re_evaluates_a_recorded_run_with_other_weights(tmp_path):
    """`replay compare --set bwts.weights=...` on a uniform BWTS run re-runs it with those weights:
    the same steps as recording that run with them directly."""
    import json

    from ink.compose import compose
    from ink.record import record, execute
    from ink.build import build

    trace = tmp_path / "t.mcap"
    record(compose(["planner=bwts", "planner.belief=hv", "env.world=v:4:2"]), trace)
    out = tmp_path / "rows.json"
    res = subprocess.run([sys.executable, "-m", "replay", "compare", str(trace), "--planners", "bwts", "--set",
                          "bwts.weights=doors_low:4", "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    rows = {(r["mode"], tuple(r["candidate_options"])): r for r in json.loads(out.read_text())}
    option = ("planner.weights=doors_low:4",)
    direct = execute(build(compose(["planner=bwts", "planner.belief=hv", "planner.weights=doors_low:4",
                                    "env.world=v:4:2"])), lambda m: None)
    assert rows[("closed_loop", option)]["steps"] == direct[0].steps != rows[("closed_loop", ())]["steps"]
    assert rows[("open_loop", option)]["agreement"] < 1.0, "the weights change its decisions here"


def test_inkbwts_weighs_the_sets_it_generates():
    """InK-BWTS (no prior) applies planner.weights to every belief set it generates from the map:
    its line worlds (labels h:LINE:OPENING in the box) weigh as the rule says."""
    from ink.build import build
    from ink.compose import compose
    from ink.record import execute

    run = build(compose(["planner=bwts", "planner.weights=doors_high:4", "env.world=h:5:8"]))
    (result,) = execute(run, lambda m: None)
    belief = run.planner.inner.belief
    assert result.outcome == "reached" and belief.weighted
    # each line world weighs as the whole line of the box would have it (the generated set keeps
    # only the openings the map allows): 1 + 3 x opening / (the box's cells along the line - 1)
    h, w = belief.shape
    expect = np.array([1 + 3 * int(lab.split(":")[2]) / ((w if lab[0] == "h" else h) - 1) if lab[:2] in ("h:", "v:") else 1.0
                       for lab in belief.labels])
    assert np.allclose(belief.probabilities, expect / expect.sum())
    plain = build(compose(["planner=bwts", "env.world=h:5:8"]))
    execute(plain, lambda m: None)
    assert not plain.planner.inner.belief.weighted


def test_bamcp_over_worlds_draws_each_world_by_its_weight():
    """Root sampling (transitions=worlds) draws a world consistent with the map with its prior
    probability: 40,000 draws on W_h under doors_high:16 (weights 1 ... 16) match the probabilities
    within 5 standard errors each (a uniform draw is 10+ away on the heaviest worlds)."""
    from ink.config import planner_conf
    from ink.core.grid import GridMap
    from ink.planners.bamcp import BAMCPPlanner

    belief = one_wall_worlds("h")
    weighted = belief.with_weights(weighting("doors_high:16", belief.labels, belief.shape))
    planner = BAMCPPlanner(planner_conf("bamcp", transitions="worlds", belief="h"), 5, weighted)
    knowledge = GridMap.unknown(belief.shape)
    planner.reset(knowledge, (0, 0), (9, 9))
    draw = planner._sampler(knowledge)
    counts = np.zeros(len(belief))
    n = 40_000
    for _ in range(n):
        draw()
        counts[planner._world] += 1
    p = weighted.probabilities
    assert np.all(np.abs(counts / n - p) <= 5 * np.sqrt(p * (1 - p) / n))
