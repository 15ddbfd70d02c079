"""The compiled parts (BWTS's tree, the exact solver, the rollouts) take belief sets of any size and
any memory layout, and give what their Python versions give.

Belief sets of every size from 1 to 200 worlds are W_hv's six 3x3 worlds repeated cyclically, so
every 64-bit word of a bitset carries worlds with and without each wall: a bitset that is read with
the wrong layout or padding (the crash at 63, 127 and 191 worlds was a strided ``packbits`` of a
transposed array) mixes them and changes the values."""

import numpy as np
import pytest

from ink.core.belief import BeliefSet, one_wall_worlds
from ink.planners.bwts import BWTS, bitset
from ink.planners.compiled import compiled
from ink.planners.exact import ExactSolver
from ink.planners.rollouts import simulate

SIZES = list(range(1, 201))
START = (0, 0)


def cyclic(n: int) -> tuple[BeliefSet, tuple[int, int]]:
    """n worlds: W_hv on 3x3 (6 worlds) repeated, world i = W_hv[i % 6]."""
    goal = (2, 2)
    base = one_wall_worlds("h", (3, 3), START, goal).union(one_wall_worlds("v", (3, 3), START, goal))
    walls = np.stack([base.walls[i % len(base)] for i in range(n)])
    return BeliefSet(walls, tuple(f"{i}:{base.labels[i % len(base)]}" for i in range(n))), goal


def complete_tree(node):
    """(cell, size, q, ((action, q, minus, plus), ...)) of a complete search tree."""
    kids = tuple(sorted((c.action, round(c.q, 9), complete_tree(c.minus) if c.minus else None,
                         complete_tree(c.plus) if c.plus else None) for c in node.children))
    return (node.cell, node.size, round(node.q, 9), kids)


@pytest.mark.parametrize("n", [1, 63, 64, 65, 127, 128, 191, 200])
def test_bitset_is_contiguous_and_holds_each_world_at_its_bit(n):
    rng = np.random.default_rng(n)
    flags = rng.random((n, 17)) < 0.5
    bits = bitset(flags.T)  # transposed: the layout that made packbits return a strided view
    assert bits.flags.c_contiguous and bits.shape == (17, 8 * -(-n // 64))
    words = np.frombuffer(bits.tobytes(), dtype="<u8").reshape(17, -1)
    for cell in range(17):
        got = [bool(int(words[cell, i // 64]) >> (i % 64) & 1) for i in range(n)]
        assert got == list(flags[:, cell])
        assert all(int(words[cell, i // 64]) >> (i % 64) & 1 == 0 for i in range(n, 64 * words.shape[1]))


@pytest.mark.skipif(compiled("_bwts") is None, reason="the compiled BWTS search is not built")
def test_compiled_bwts_tree_equals_python_tree_for_every_size():
    for n in SIZES:
        belief, goal = cyclic(n)
        trees = []
        for backend in ("python", "c"):
            bw = BWTS(belief, goal, seed=n, backend=backend)
            root = bw.root(START)
            stats = bw.search(root, 100_000)
            assert stats.complete, (n, backend)
            trees.append(complete_tree(root))
        assert trees[0] == trees[1], f"{n} worlds: the compiled tree differs from the Python tree"


@pytest.mark.skipif(compiled("_exact") is None, reason="the compiled exact solver is not built")
def test_compiled_exact_solver_equals_python_for_every_size():
    for n in SIZES:
        belief, goal = cyclic(n)
        c = ExactSolver(belief, goal, backend="c")
        py = ExactSolver(belief, goal, backend="python")
        assert c.value(START) == pytest.approx(py.value(START), abs=1e-9), n
        # a subset given as a strided, unsorted index array
        idx = np.arange(n)[::-2]  # descending, a strided view
        assert c.value(START, idx) == pytest.approx(py.value(START, idx.copy()), abs=1e-9), n


@pytest.mark.skipif(compiled("_rollouts") is None, reason="the compiled rollouts are not built")
@pytest.mark.parametrize("layout", ["c", "fortran", "strided"])
def test_compiled_rollouts_equal_numpy_for_every_size_and_layout(layout):
    for n in SIZES[:: 7 if layout != "c" else 1]:
        belief, goal = cyclic(n)
        walls = belief.walls
        if layout == "fortran":
            walls = np.asfortranarray(walls)
        elif layout == "strided":
            walls = np.repeat(walls, 2, axis=0)[::2]
        ref = simulate(belief.walls, START, goal, None, True, backend="numpy")
        fast = simulate(walls, START, goal, None, True, backend="c")
        np.testing.assert_array_equal(fast[0], ref[0], err_msg=f"{n} worlds, {layout}")
        np.testing.assert_array_equal(fast[1], ref[1], err_msg=f"{n} worlds, {layout}")


def test_the_deterministic_chance_rule_builds_the_same_complete_tree():
    """chance_rule=deterministic (descend to the chance child of fewer visits per unit of mass) in
    the Python search: once complete, the tree the sampled rule builds."""
    for n in (4, 9):
        trees = []
        for rule in ("deterministic", "sample"):
            belief, goal = cyclic(n)
            bw = BWTS(belief, goal, seed=n, chance_rule=rule, backend="python")
            root = bw.root(START)
            assert bw.search(root, 100_000).complete, (n, rule)
            trees.append(complete_tree(root))
        assert trees[0] == trees[1], n


def test_the_python_search_descends_to_the_action_of_least_lower_confidence_bound():
    """Alg. 1's selection, checked iteration by iteration on a partial tree: once the root's actions
    are all tried, an iteration visits the incomplete child of least q - c_e sqrt(ln N / n) (N the
    root's visits, this iteration's included; the first such child on a tie)."""
    import math

    belief, goal = cyclic(20)
    bw = BWTS(belief, goal, seed=0, backend="python")
    root = bw.root(START)
    checked = 0
    for _ in range(300):
        cand = [c for c in root.children if not c.complete] if not root.untried else []
        before = [c.visits for c in root.children]
        if cand:
            log_n = math.log(root.visits + 1)
            best = min(cand, key=lambda c: c.q - bw.c_e * math.sqrt(log_n / c.visits))
        bw.search(root, 1)
        if cand:
            assert [c for c, b in zip(root.children, before) if c.visits != b] == [best], checked
            checked += 1
    assert checked > 200 and not root.complete


def test_the_python_and_numpy_backends_never_touch_the_compiled_code(monkeypatch):
    """backend=numpy (rollouts) and backend=python (exact) are the references: they run, and give
    the values, where the extensions are not built; backend=c is then refused."""
    import ink.planners.exact as exact
    import ink.planners.rollouts as rollouts

    belief, goal = cyclic(9)
    want = ExactSolver(belief, goal, backend="python").value(START)
    ref = rollouts.simulate(belief.walls, START, goal, backend="numpy")
    monkeypatch.setattr(rollouts, "compiled", lambda name: (_ for _ in ()).throw(AssertionError(f"{name} touched")))
    monkeypatch.setattr(exact, "compiled_available", lambda: False)
    assert np.array_equal(rollouts.simulate(belief.walls, START, goal, backend="numpy"), ref)
    assert ExactSolver(belief, goal, backend="python").value(START) == want
    with pytest.raises(Exception, match="not built"):
        ExactSolver(belief, goal, backend="c")


def test_the_sampled_chance_rule_splits_descents_by_the_worlds_mass():
    """chance_rule=sample (Python search): while both outcomes of a chance node are open, a descent
    goes to each with the probability of its worlds' mass, so the visits split as the masses do."""
    belief, goal = cyclic(40)
    bw = BWTS(belief, goal, seed=0, backend="python")
    root = bw.root(START)
    bw.search(root, 400)
    open_nodes = [c for c in root.children if c.minus is not None and c.plus is not None and c.visits >= 100
                  and not c.minus.complete and not c.plus.complete]
    assert open_nodes
    for c in open_nodes:
        share = c.minus.visits / (c.minus.visits + c.plus.visits)
        assert abs(share - c.minus.mass / (c.minus.mass + c.plus.mass)) < 0.1, (share, c.minus.mass, c.plus.mass)


def test_the_goal_node_is_complete_on_a_grid_of_more_than_256_cells():
    """A node at the goal is solved (complete, value 0) on a 17 x 17 grid too: the goal's flat index,
    288, is past CPython's cached small ints (a mutant compared the indices with 'is')."""
    walls = np.zeros((2, 17, 17), dtype=bool)
    walls[1, 8, :16] = True  # one world with a wall across, open at its right end
    bw = BWTS(BeliefSet(walls, ("open", "h:8:16")), (16, 16), backend="python")
    goal = 16 * 17 + 16
    node = bw.node(int(str(goal)), 0, np.arange(2))  # the index as another int object, as a search computes it
    assert node.complete and node.rollout == 0.0
