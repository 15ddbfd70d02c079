"""BWTS (Belief World Tree Search, the paper's Alg. 1) and the BWTS planner.

Decision nodes are (v, W) with W a subset of the belief set (a Python int bitmask over worlds,
plus the index array); chance nodes (v, a, W) have two children: (v, W-) where the target cell
v^a is a wall (the agent bumps and stays) and (v^a, W+) where it is free. Children with an empty
belief are not created; a child that repeats an ancestor's (v, W) makes the action cost +inf
(cycle avoidance). |W| = 1 nodes are leaves valued by the shortest path in that world.

One iteration = selection (LCB at decision nodes, size-proportional sampling at chance nodes, or
the paper's deterministic ``argmin N(child) |W \\ child|``) -> expansion of one random untried
action -> strategic rollouts of the two new children (:mod:`ink.planners.rollouts`) ->
backpropagation (chance Q = mass-weighted mean, decision Q = min_a 1 + Q(a); a world's mass is
its prior weight, 1 each when the belief set is uniform, so a weighted set's Q is the expected cost
under its weights: the worlds consistent with a node weigh as the prior conditioned on them). A decision node
keeps its own rollout value as an option, so every Q is the cost of a policy that exists
(tree moves, then a strategy). Search stops after ``iterations`` or when the tree is complete
(every branch solved exactly).

Planner policy: follow the tree's best action; when the agent reaches a node whose best option
is still "follow a rollout strategy" (a part of the tree never expanded), search on from that
(v, W) keeping its subtree (a rebuild of ``rebuild_iterations``); if the strategy is still best,
execute it to the goal. So the policy's expected cost is the root's Q, never worse than the best
strategy. Trees are cached by (v, W), so one policy serves every world of a belief set.

Two implementations of the search: ``ink/planners/_bwts.c`` (the default where the install built
it; its nodes are read through :class:`TreeNode`) and the Python one here (``backend="python"``,
the reference). They follow the same rules but draw different random numbers.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ink.core.belief import BeliefSet
from ink.core.grid import Cell, flat_successors
from ink.planners.compiled import compiled, not_built
from ink.planners.rollouts import RolloutTable, strategy_names

INF = float("inf")


class DNode:
    """Decision node (v, W)."""

    __slots__ = ("cell", "mask", "idx", "size", "mass", "visits", "rollout", "q", "children", "untried", "complete",
                 "open")

    def __init__(self, cell: int, mask: int, idx: np.ndarray, rollout: float, complete: bool,
                 mass: float | None = None) -> None:
        """``mass``: the worlds' prior weight (default: their number, the uniform prior)."""
        self.cell, self.mask, self.idx, self.size = cell, mask, idx, len(idx)
        self.mass = float(len(idx)) if mass is None else mass
        self.visits = 0
        self.rollout = rollout
        self.q = rollout
        self.children: list[CNode] = []
        self.untried: list[int] = [] if complete else [0, 1, 2, 3]
        self.complete = complete
        self.open = 0  # children not complete (kept by expansion and backpropagation)


class CNode:
    """Chance node (v, a, W) with children minus = (v, W-) and plus = (v^a, W+)."""

    __slots__ = ("action", "visits", "q", "minus", "plus", "complete")

    def __init__(self, action: int, minus: DNode | None, plus: DNode | None, q: float, complete: bool) -> None:
        self.action, self.minus, self.plus = action, minus, plus
        self.visits = 0
        self.q = q
        self.complete = complete


def clone(node: DNode) -> DNode:
    """A deep copy of a decision node's subtree (the world index arrays are shared: never mutated)."""
    out = DNode.__new__(DNode)
    for k in DNode.__slots__:
        setattr(out, k, getattr(node, k))
    out.untried = list(node.untried)
    out.children = []
    for ch in node.children:
        c = CNode.__new__(CNode)
        for k in CNode.__slots__:
            setattr(c, k, getattr(ch, k))
        c.minus = clone(ch.minus) if ch.minus is not None else None
        c.plus = clone(ch.plus) if ch.plus is not None else None
        out.children.append(c)
    return out


def bitset(flags: np.ndarray) -> np.ndarray:
    """World sets as ``_bwts.c`` reads them: the last axis (one flag per world) packed into
    little-endian 64-bit words, zero-padded (``uint8[..., 8 * words]``), C-contiguous whatever the
    input's layout (``packbits`` of a transposed array is a strided view)."""
    flags = np.asarray(flags, dtype=bool)
    pad = -flags.shape[-1] % 64
    padded = np.concatenate([flags, np.zeros(flags.shape[:-1] + (pad,), dtype=bool)], axis=-1)
    return np.ascontiguousarray(np.packbits(padded, axis=-1, bitorder="little"))


class TreeNode:
    """A decision node of a compiled tree (``_bwts.Tree``), read through the tree: the attributes of
    :class:`DNode` that the policy uses."""

    __slots__ = ("tree", "id", "_idx")

    def __init__(self, tree: object, id: int) -> None:
        self.tree, self.id, self._idx = tree, id, None

    def _info(self, k: int) -> object:
        return self.tree.info(self.id)[k]  # type: ignore[attr-defined]

    cell = property(lambda self: self._info(0))
    size = property(lambda self: self._info(1))
    visits = property(lambda self: self._info(2))
    rollout = property(lambda self: self._info(3))
    q = property(lambda self: self._info(4))
    complete = property(lambda self: self._info(5))

    @property
    def mask(self) -> int:
        return int.from_bytes(self.tree.mask(self.id), "little")  # type: ignore[attr-defined]

    @property
    def idx(self) -> np.ndarray:
        if self._idx is None:
            bits = np.unpackbits(np.frombuffer(self.tree.mask(self.id), np.uint8), bitorder="little")  # type: ignore[attr-defined]
            self._idx = np.flatnonzero(bits)
        return self._idx

    @property
    def children(self) -> list[TreeChance]:
        node = lambda i: TreeNode(self.tree, i) if i >= 0 else None  # noqa: E731
        return [TreeChance(a, q, done, visits, node(m), node(p))
                for a, q, done, visits, m, p in self.tree.children(self.id)]  # type: ignore[attr-defined]


@dataclass(frozen=True)
class TreeChance:
    """A chance node of a compiled tree, as read (see :class:`CNode`)."""

    action: int
    q: float
    complete: bool
    visits: int
    minus: TreeNode | None
    plus: TreeNode | None


@dataclass
class SearchStats:
    iterations: int = 0
    nodes: int = 0
    complete: bool = False
    seconds: float = 0.0


class BWTS:
    """One BWTS search over a belief set toward a goal; :meth:`search` grows the tree from a root."""

    def __init__(self, belief: BeliefSet, goal: Cell, c_e: float = 1.5, chance_rule: str = "sample",
                 seed: int = 0, rollouts: RolloutTable | None = None, backend: str = "auto") -> None:
        """``rollouts`` sets the strategy set (default: all 10 of :mod:`ink.planners.rollouts`);
        ``backend``: ``"c"`` (the compiled search), ``"python"``, or ``"auto"`` (C where built)."""
        # chance_rule and backend are checked once, by planner=bwts's schema (ink.config.BWTSConf)
        lib = compiled("_bwts") if backend != "python" else None
        if backend == "c" and lib is None:
            raise not_built("BWTS search")
        self.belief, self.goal = belief, goal
        self.h, self.w = belief.shape
        self.goal_index = goal[1] * self.w + goal[0]
        self.c_e, self.chance_rule = c_e, chance_rule
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.rollouts = rollouts or RolloutTable(belief, goal)
        n = len(belief)
        flat = belief.walls.reshape(n, -1)
        self.flat = flat
        self.dist = belief.goal_distances(goal).reshape(n, -1)
        self.succ = flat_successors((self.h, self.w))  # successor per action, -1 off the grid
        self.stats = SearchStats()
        self.tree = None if lib is None else self._compiled_tree(lib)
        if self.tree is None:  # wall_bits[c]: bitmask of the worlds with a wall at flat cell c
            weights = [1 << i for i in range(n)]
            self.wall_bits = [sum(weights[i] for i in np.flatnonzero(flat[:, c])) for c in range(self.h * self.w)]

    def _compiled_tree(self, lib: object) -> object:
        n, ncells = self.flat.shape
        wall_bits = bitset(self.flat.T)  # per cell: the worlds with a wall there
        n_strat = len(strategy_names(self.rollouts.targets, self.rollouts.sweeps))
        table = self.rollouts  # not self: the tree (not garbage-collected) must not hold a cycle back to it
        costs = lambda c: np.ascontiguousarray(table.costs(c), dtype=np.float64)  # noqa: E731
        return lib.Tree(n, ncells, self.goal_index, float(self.c_e), self.chance_rule == "sample",  # type: ignore[attr-defined]
                        n_strat, wall_bits, np.ascontiguousarray(self.dist, dtype=np.float64),
                        np.ascontiguousarray(self.succ, dtype=np.int32), costs,
                        None if self.belief.weights is None else np.ascontiguousarray(self.belief.weights, dtype=np.float64))

    # -- nodes --------------------------------------------------------------------------------
    def node(self, cell: int, mask: int, idx: np.ndarray) -> DNode:
        mass = self.belief.mass(idx)
        if cell == self.goal_index:
            return DNode(cell, mask, idx, 0.0, True, mass)
        if len(idx) == 1:
            return DNode(cell, mask, idx, float(self.dist[idx[0], cell]), True, mass)
        return DNode(cell, mask, idx, self.rollouts.value(cell, idx), False, mass)

    def root(self, cell: Cell, idx: np.ndarray | None = None) -> DNode | TreeNode:
        idx = np.arange(len(self.belief)) if idx is None else np.sort(np.asarray(idx, dtype=np.int64))
        flat_cell = cell[1] * self.w + cell[0]
        if self.tree is not None:
            member = np.zeros(len(self.belief), dtype=bool)
            member[idx] = True
            return TreeNode(self.tree, self.tree.new_node(flat_cell, bitset(member).tobytes()))  # type: ignore[attr-defined]
        mask = sum(1 << int(i) for i in idx)
        return self.node(flat_cell, mask, idx)

    def clone(self, node: DNode | TreeNode) -> DNode | TreeNode:
        """A private copy of a node's subtree (see :func:`clone`)."""
        if isinstance(node, TreeNode):
            return TreeNode(node.tree, node.tree.clone(node.id))  # type: ignore[attr-defined]
        return clone(node)

    # -- the four stages ----------------------------------------------------------------------
    def search(self, root: DNode | TreeNode, iterations: int) -> SearchStats:
        t0 = time.perf_counter()
        stats = self.stats = SearchStats()
        # seeded by the root: a search's result does not depend on the searches made before it,
        # so a world's episode is the same alone (python -m ink.run) or within a benchmark sweep
        entropy = [self.seed, root.cell, root.mask, root.visits]
        if isinstance(root, TreeNode):
            seed = int(np.random.SeedSequence(entropy).generate_state(1, np.uint64)[0])
            stats.iterations, complete, stats.nodes = root.tree.search(root.id, iterations, seed)  # type: ignore[attr-defined]
            stats.complete = bool(complete)
            stats.seconds = time.perf_counter() - t0
            return stats
        self.rng = np.random.default_rng(entropy)
        for _ in range(iterations):
            if root.complete:
                break
            self._iterate(root)
            stats.iterations += 1
        stats.complete = root.complete
        stats.seconds = time.perf_counter() - t0
        return stats

    def _iterate(self, root: DNode) -> None:
        # The hot loop: selection is written out here (not split into helper calls), which halves
        # a search's time in CPython; the decisions and the random draws are the same.
        # 1. selection: LCB at decision nodes, the chance rule at chance nodes
        path: list[tuple[DNode, CNode | None]] = []
        c_e, sqrt = self.c_e, math.sqrt
        sample = self.chance_rule == "sample"
        u = root
        while True:
            u.visits += 1
            if u.untried:
                break
            best, best_score = None, INF
            log_n = math.log(u.visits)
            for c in u.children:
                if not c.complete:
                    score = c.q - c_e * sqrt(log_n / c.visits)
                    if score < best_score:
                        best, best_score = c, score
            if best is None:  # every action is solved: this node is complete
                # (incomplete children with q = inf can only be cycles, which are complete)
                u.complete = True
                path.append((u, None))
                self._backpropagate(path)
                return
            best.visits += 1
            path.append((u, best))
            m, p = best.minus, best.plus
            if m is None or m.complete:
                u = p  # type: ignore[assignment]
            elif p is None or p.complete:
                u = m
            elif sample:
                u = m if self.rng.random() * (m.mass + p.mass) < m.mass else p
            else:  # deterministic: argmin N(child) * |W \ child|
                u = m if m.visits * p.mass <= p.visits * m.mass else p  # in mass
        # 2. expansion
        a = u.untried.pop(int(self.rng.integers(len(u.untried))))
        on_path = {(n.cell, n.mask) for n, _ in path}
        on_path.add((u.cell, u.mask))
        ch = self._expand(u, a, on_path)
        u.children.append(ch)
        if not ch.complete:
            u.open += 1
        ch.visits += 1
        path.append((u, ch))
        # 3. rollouts happened when the children were created; 4. backpropagation
        self._backpropagate(path)

    def _expand(self, u: DNode, a: int, on_path: set[tuple[int, int]]) -> CNode:
        target = self.succ[u.cell][a]
        if target < 0:  # off the grid: always a bump back to (v, W) itself
            return CNode(a, None, None, INF, True)
        wall = u.mask & self.wall_bits[target]
        free = u.mask & ~self.wall_bits[target]
        if (wall and (u.cell, wall) in on_path) or (free and (target, free) in on_path) or wall == u.mask:
            return CNode(a, None, None, INF, True)  # cycle: never optimal
        minus = plus = None
        self.stats.nodes += 1
        if wall:
            widx = u.idx[self.flat[u.idx, target]]
            minus = self.node(u.cell, wall, widx)
        if free:
            fidx = u.idx if not wall else u.idx[~self.flat[u.idx, target]]
            plus = self.node(target, free, fidx)
        ch = CNode(a, minus, plus, 0.0, False)
        self._update_chance(ch, u.mass)
        return ch

    @staticmethod
    def _update_chance(ch: CNode, mass: float) -> None:
        q, complete = 0.0, True
        for child in (ch.minus, ch.plus):
            if child is not None:
                q += child.mass * child.q
                complete &= child.complete
        ch.q = q / mass
        ch.complete = complete

    def _backpropagate(self, path: list[tuple[DNode, CNode | None]]) -> None:
        for u, ch in reversed(path):
            if ch is not None and ch.q != INF:
                was = ch.complete
                self._update_chance(ch, u.mass)
                if ch.complete and not was:
                    u.open -= 1
            done = not u.untried and not u.open
            best = INF if done else u.rollout  # an unfinished node may still follow its strategy
            for c in u.children:
                if 1.0 + c.q < best:
                    best = 1.0 + c.q
            u.q = best
            if done:
                u.complete = True

    # -- policy -------------------------------------------------------------------------------
    @staticmethod
    def best_action(u: DNode) -> CNode | None:
        """The expanded action with the smallest Q, if it beats following a rollout strategy."""
        best = min(u.children, key=lambda c: c.q, default=None)
        if best is None or best.q == INF:
            return None
        if not u.complete and 1.0 + best.q > u.rollout:
            return None
        return best
