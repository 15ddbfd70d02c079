"""Exact optimal expected cost C* over a belief set (our reference; the paper only proves convergence).

AND-OR search over (cell, belief) with memoisation. Within one belief the moves through cells
that are free in every world are deterministic, so a decision is "walk (shortest path over the
certainly-free cells) to some cell u, then probe an uncertain neighbour c": that probe splits the
belief into the worlds where c is a wall (the agent stays at u) and those where it is free (the
agent is in c). Probes are tried in order of an admissible lower bound and cut off as soon as the
bound reaches the best value found (depth-first branch and bound).

The bound exploits the structure of line worlds: worlds that differ only in where the single
opening of one wall line is (a *group*, e.g. the 10 worlds of one row in W_h) produce identical
observations until the opening is probed, so any policy probes their candidate openings in one
fixed order; if the agent must cross the line, the k remaining candidates cost at least
0 + 1 + ... + (k-1) bumps in total. Hence, with d_w the shortest distance in world w,

    h(v, W) = mean_{w in W} d_w(v) + sum_groups [line separates v from goal] * k (k - 1) / 2 / |W|.

On W_h from (0, 0) to (9, 9) this bound is 18 + 4.5 = 22.5 = C*, which the search then confirms.

With prior weights (``BeliefSet.weights``) the solver computes C*_w, the optimal expected cost under
them: each outcome of a probe weighs its worlds' mass, and the bound takes the weighted mean
distance and, per group, the fewest expected bumps of any probing order (the j-th candidate probed,
from 0, costs j bumps in its world: least when the heaviest go first). Uniform weights are the
unweighted search, unchanged. Worlds of weight 0 cannot be the true one and are left out.

Two searches give the same values: the compiled one (``_exact.c``, built by the install; the
default wherever it is built, for up to 256 worlds on up to 256 cells), which adds a threshold
search, bitsets, the transpose symmetry and a tighter bound for beliefs that mix line groups
(sum over groups of |S_g| / |S| C*(v, S_g), each group solved exactly), and this module's Python
search (``backend="python"``, the reference the tests compare it with, and the fallback where no
C compiler was found).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ink.config import ExactConf
from ink.core.belief import BeliefSet, LineLabel
from ink.core.grid import DELTAS, Cell, GridMap, flat_successors
from ink.core.search import UNREACHABLE, distance_field
from ink.planners.base import Decision, NoPathError
from ink.planners.compiled import compiled, not_built


class BudgetExceeded(RuntimeError):
    """The exact search needed more nodes than its budget allows."""


def line_groups(belief: BeliefSet) -> tuple[np.ndarray, list[np.ndarray]]:
    """Group worlds that are identical except for the opening of one full wall line.

    Returns ``group_of[n]`` and, per group, the wall grid with the line completely closed.
    Worlds labelled ``"h:LINE:OPENING"`` / ``"v:LINE:OPENING"`` (as every builder names them) are
    grouped by (orientation, line) and checked to really differ only along that line; any other
    world is a group of its own.
    """
    h, w = belief.shape
    keys: dict[tuple, int] = {}
    group_of = np.empty(len(belief), dtype=np.int64)
    closed: list[np.ndarray] = []
    for i, label in enumerate(belief.labels):
        wall = LineLabel.parse(label)
        world = belief.walls[i]
        key: tuple
        if wall is not None:
            full = world.copy()
            if wall.orientation == "h":
                full[wall.line, :] = True
            else:
                full[:, wall.line] = True
            key = (wall.orientation, wall.line, full.tobytes())
        else:
            full, key = world, ("world", i)
        if key not in keys:
            keys[key] = len(closed)
            closed.append(full)
        group_of[i] = keys[key]
    return group_of, closed


@dataclass
class _Choice:
    value: float
    target: Cell | None  # cell u to walk to (None: walk to the goal)
    probe: Cell | None  # uncertain neighbour of u to step into


def transpose_permutation(belief: BeliefSet, goal: Cell) -> np.ndarray | None:
    """``perm[i]``: the world that is world i transposed (a permutation, also where the set repeats a
    world), when the belief set is closed under the diagonal transpose and the goal lies on the
    diagonal (then C*(v, S) = C*(v^T, S^T)); else None."""
    h, w = belief.shape
    if h != w or goal[0] != goal[1]:
        return None
    copies: dict[bytes, list[int]] = {}  # a world's bytes -> the indices of its copies (a set may repeat a world)
    for i, world in enumerate(belief.walls):
        copies.setdefault(world.tobytes(), []).append(i)
    perm = np.empty(len(belief), dtype=np.int16)
    for i, world in enumerate(belief.walls):
        mine, theirs = copies[world.tobytes()], copies.get(np.ascontiguousarray(world.T).tobytes(), [])
        if len(theirs) != len(mine):
            return None
        perm[i] = theirs[mine.index(i)]  # the k-th copy of a world <-> the k-th copy of its transpose: a bijection
    return perm


def compiled_available() -> bool:
    return compiled("_exact") is not None


PROGRESS_EVERY = 1 << 20  # nodes between two progress calls of the compiled search


class ExactSolver:
    """Optimal expected cost and policy over a belief set, for one goal.

    ``backend``: ``"auto"`` (the compiled search where it is built and fits, else Python),
    ``"c"`` or ``"python"``. ``progress(nodes, entries)`` is called every 2^20 nodes (compiled only; its clock, for
    ``seconds_budget``, is read every 2^10).
    ``symmetry``, ``thresholds`` and ``group_values`` switch the compiled search's additions off,
    for measuring them."""

    def __init__(self, belief: BeliefSet, goal: Cell, node_budget: int = 2_000_000, backend: str = "auto",
                 progress=None, symmetry: bool = True, thresholds: bool = True, group_values: bool = True,
                 seconds_budget: float | None = None) -> None:
        # backend is checked once, by planner=exact's schema (ink.config.ExactConf)
        if belief.weights is not None and not belief.weights.all():
            raise ValueError("the exact solver takes worlds of weight > 0: drop the others first (BeliefSet.possible)")
        self.belief, self.goal, self.node_budget, self.seconds_budget = belief, goal, node_budget, seconds_budget
        self.progress = progress
        self._deadline: float | None = None  # of the Python search under way (seconds_budget)
        self.h, self.w = belief.shape
        n = len(belief)
        self.flat = belief.walls.reshape(n, -1)
        self.dist = belief.goal_distances(goal).reshape(n, -1).astype(np.float64)
        self.group_of, closed = line_groups(belief)
        reach = np.stack([distance_field(c, goal).reshape(-1) < UNREACHABLE for c in closed])
        self.must_cross = ~reach  # [group, cell]: the closed line cuts this cell off the goal
        self.n_groups = len(closed)
        self.succ = flat_successors(belief.shape)
        self.memo: dict[tuple[int, bytes], _Choice] = {}
        self._nodes = 0
        fits = len(belief) <= 256 and self.h * self.w <= 256
        if backend == "c" and not compiled_available():
            raise not_built("exact solver")
        if backend == "c" and not fits:
            raise ValueError("the compiled exact solver takes up to 256 worlds on up to 256 cells; use backend='python'")
        self._c = None
        if backend != "python" and fits and compiled_available():
            Solver = compiled("_exact").Solver
            dist = np.ascontiguousarray(np.minimum(self.dist, UNREACHABLE).astype(np.int32).T)
            self._c = Solver(np.ascontiguousarray(self.flat, dtype=np.uint8), dist,
                             np.ascontiguousarray(self.group_of, dtype=np.int16),
                             np.ascontiguousarray(self.must_cross, dtype=np.uint8),
                             self.n_groups, (self.h, self.w), goal[1] * self.w + goal[0],
                             self._symmetry(goal) if symmetry else None, node_budget,
                             self._tick if progress is not None or seconds_budget is not None else None,
                             int(not thresholds), int(group_values),
                             None if belief.weights is None else np.ascontiguousarray(belief.weights, dtype=np.float64))

    def _symmetry(self, goal: Cell) -> np.ndarray | None:
        """The transpose permutation where it maps every world to one of the same weight."""
        perm = transpose_permutation(self.belief, goal)
        w = self.belief.weights
        if perm is None or w is None or np.array_equal(w, w[perm]):
            return perm
        return None

    @property
    def nodes(self) -> int:
        """Belief states expanded so far."""
        return self._c.nodes if self._c is not None else self._nodes

    @property
    def backend(self) -> str:
        return "python" if self._c is None else "c"

    # -- public API ---------------------------------------------------------------------------
    def value(self, start: Cell, idx: np.ndarray | None = None) -> float:
        """C*(start, W): the optimal expected number of steps (moves + bumps) to the goal."""
        idx = np.arange(len(self.belief)) if idx is None else idx
        return self.choice(start, idx).value

    def bound(self, cell: int, idx: np.ndarray) -> float:
        """The admissible lower bound h(v, W) described in the module docstring."""
        w = self.belief.weights
        if w is None:
            base = self.dist[idx, cell].mean()
            counts = np.bincount(self.group_of[idx], minlength=self.n_groups)
            bumps = (counts * (counts - 1) / 2.0 * self.must_cross[:, cell]).sum()
            return float(base + bumps / len(idx))
        mass = w[idx].sum()
        base = (w[idx] * self.dist[idx, cell]).sum() / mass
        bumps = 0.0
        for g in np.unique(self.group_of[idx]):
            if self.must_cross[g, cell]:
                ws = np.sort(w[idx[self.group_of[idx] == g]])[::-1]  # the heaviest probed first
                bumps += float((np.arange(len(ws)) * ws).sum())
        return float(base + bumps / mass)

    def _tick(self, nodes: int, entries: int) -> None:
        """Every 2^10 nodes: the time budget, and every 2^20 (compiled) the progress."""
        if self.progress is not None and (self._c is None or nodes % PROGRESS_EVERY == 0):
            self.progress(nodes, entries)
        if self._deadline is not None and time.monotonic() > self._deadline:
            raise BudgetExceeded(f"exact search exceeded its budget of {self.seconds_budget:g} s ({nodes} nodes) on a "
                                 f"belief of {len(self.belief)} worlds; raise seconds_budget (planner.seconds_budget) or use a smaller belief set")

    def choice(self, cell: Cell, idx: np.ndarray) -> _Choice:
        v, idx = cell[1] * self.w + cell[0], np.sort(np.asarray(idx, dtype=np.int64))
        self._deadline = None if self.seconds_budget is None else time.monotonic() + self.seconds_budget
        if self._c is None:
            return self._solve(v, idx)
        BudgetError = compiled("_exact").BudgetError
        try:
            value, u, c = self._c.choice(v, np.ascontiguousarray(idx, dtype=np.int64))
        except BudgetError as exc:
            raise BudgetExceeded(str(exc)) from None
        cells = [None if k < 0 else (k % self.w, k // self.w) for k in (u, c)]
        return _Choice(value, cells[0], cells[1])

    # -- search -------------------------------------------------------------------------------
    def _solve(self, v: int, idx: np.ndarray) -> _Choice:
        key = (v, idx.tobytes())
        hit = self.memo.get(key)
        if hit is not None:
            return hit
        self._nodes += 1
        if self._nodes > self.node_budget:
            raise BudgetExceeded(
                f"exact search exceeded its budget of {self.node_budget} nodes on a belief of "
                f"{len(self.belief)} worlds; raise node_budget (planner.node_budget) or use a smaller belief set"
            )
        if self._nodes % 1024 == 0:
            self._tick(self._nodes, len(self.memo))
        goal = self.goal[1] * self.w + self.goal[0]
        if v == goal:
            result = _Choice(0.0, None, None)
        elif len(idx) == 1:
            result = _Choice(float(self.dist[idx[0], v]), None, None)
        else:
            result = self._search(v, idx, goal)
        self.memo[key] = result
        return result

    def _search(self, v: int, idx: np.ndarray, goal: int) -> _Choice:
        walls = self.flat[idx]
        any_wall, all_wall = walls.any(0), walls.all(0)
        free = ~any_wall
        uncertain = any_wall & ~all_wall
        d = self._bfs(v, free)
        best = _Choice(float(d[goal]) if d[goal] < UNREACHABLE else float("inf"), None, None)
        n = self.belief.mass(idx)
        probes = []
        for u in np.flatnonzero(d < UNREACHABLE):
            for c in self.succ[u]:
                if c < 0 or not uncertain[c]:
                    continue
                wall = walls[:, c]
                minus, plus = idx[wall], idx[~wall]
                lb = d[u] + 1 + (self.belief.mass(minus) * self.bound(int(u), minus) + self.belief.mass(plus) * self.bound(c, plus)) / n
                probes.append((lb, int(u), c, minus, plus))
        probes.sort(key=lambda p: p[0])
        for lb, u, c, minus, plus in probes:
            if lb >= best.value - 1e-9:
                break
            value = d[u] + 1 + (self.belief.mass(minus) * self._solve(u, minus).value
                                + self.belief.mass(plus) * self._solve(c, plus).value) / n
            if value < best.value - 1e-12:
                best = _Choice(float(value), (u % self.w, u // self.w), (c % self.w, c // self.w))
        return best

    def _bfs(self, v: int, free: np.ndarray) -> np.ndarray:
        """Moves from ``v`` over the cells free in every world of the belief (flat)."""
        walls = ~free.reshape(self.h, self.w)
        return distance_field(walls, (v % self.w, v // self.w)).reshape(-1)


class ExactPlanner:
    """Acts optimally on a belief set by following the exact solver's choices (small sets only)."""

    name = "exact"

    def __init__(self, conf: ExactConf, belief: BeliefSet, progress=None) -> None:
        """``conf``: planner=exact's budgets; ``belief``: its prior (``conf.belief`` built by the factory)."""
        self.belief, self.node_budget, self.seconds_budget = belief, conf.node_budget, conf.seconds_budget
        self.progress = progress
        self.solvers: dict[Cell, ExactSolver] = {}

    def reset(self, knowledge: GridMap, start: Cell, goal: Cell) -> None:
        self.goal = goal
        if goal not in self.solvers:
            self.solvers[goal] = ExactSolver(self.belief, goal, self.node_budget, progress=self.progress,
                                             seconds_budget=self.seconds_budget)
        self.solver = self.solvers[goal]

    def decide(self, knowledge: GridMap, cell: Cell) -> Decision:
        idx = np.flatnonzero(self.belief.consistent_with(knowledge))
        if not len(idx):
            raise NoPathError("no world of the belief set is consistent with the knowledge map: the prior does not hold this maze (a wall or an opening it never has)")
        before = self.solver.nodes
        ch = self.solver.choice(cell, idx)
        target = self.goal if ch.target is None else ch.target
        if target == cell and ch.probe is not None:
            return Decision(ch.probe, len(idx), float(ch.value), self.solver.nodes - before)
        walls = self.solver.flat[idx].any(0).reshape(self.belief.shape)
        # walk over certainly-free cells toward the chosen cell
        dist = distance_field(walls, target)
        for dx, dy in DELTAS:
            n = (cell[0] + int(dx), cell[1] + int(dy))
            if 0 <= n[0] < self.solver.w and 0 <= n[1] < self.solver.h and dist[n[1], n[0]] == dist[cell[1], cell[0]] - 1:
                return Decision(n, len(idx), float(ch.value), self.solver.nodes - before)
        raise NoPathError(f"exact policy has no move from {cell} toward {target}")

