"""BAMCP (Guez, Silver & Dayan): Bayes-adaptive MCTS with root sampling, the baseline.

The prior treats every unknown cell independently: free with probability ``prior`` (the paper's
p_move: 1.0, 0.9 and 0.6) and a wall otherwise; a cell the agent has observed is certain. Each
simulation descends a UCT tree over action/observation histories from the root (root sampling)
and finishes with a rollout up to the horizon. Two transition models (``transitions``):

- ``"cell"``: each simulation samples one world from the posterior lazily (a cell is drawn the
  first time the simulation touches it) and keeps it: a sampled wall stays a wall;
- ``"attempt"``: the paper's p_move / p_stay reading of BAMCP's per-(state, action) model: every
  attempt to enter an unknown cell succeeds with probability ``prior``, independently;
- ``"worlds"``: BAMCP over a belief set (``planner.belief``, weighted by ``planner.weights``):
  each simulation samples one whole world among those consistent with the map, by weight (root
  sampling from the posterior over the set), and keeps it. This is the Bayes-adaptive search with
  the same structural and probabilistic prior BWTS gets, for contrast with BWTS's tree over world
  sets: BAMCP estimates values from sampled worlds and UCT, BWTS computes them over all worlds.

Two rollout policies (``rollout``): ``"random"`` (uniform actions, the paper's) and
``"shortest"`` (the standard informed rollout: follow a shortest path to the goal in the sampled
world: for ``cell`` the world is completed by sampling and searched; for ``attempt`` an unknown
cell costs 1 / prior expected steps). An independent-cell prior cannot say "exactly one wall line
with one opening", which is why this baseline loses to BWTS on W_h / W_v / W_hv.
"""

from __future__ import annotations

import heapq
import math
import random
from bisect import bisect_right
from collections import deque
from itertools import accumulate

import numpy as np

from ink.config import BAMCPConf
from ink.core.belief import BeliefSet
from ink.core.grid import WALL, Cell, GridMap, flat_successors
from ink.planners.base import Decision, NoPathError


class _Node:
    __slots__ = ("visits", "n", "q", "kids")

    def __init__(self) -> None:
        self.visits = 0
        self.n = [0, 0, 0, 0]
        self.q = [0.0, 0.0, 0.0, 0.0]
        self.kids: list[dict[int, _Node]] = [{}, {}, {}, {}]


class BAMCPPlanner:
    """BAMCP on the knowledge map; one search of ``simulations`` per decision (cost = steps)."""

    name = "bamcp"

    def __init__(self, conf: BAMCPConf, seed: int, belief: BeliefSet | None) -> None:
        """``conf``: planner=bamcp's settings (checked there once); ``seed``: the run's planner seed;
        ``belief``: the (weighted) belief set ``transitions="worlds"`` samples (None otherwise)."""
        self.belief = belief
        self.transitions, self.rollout, self.keep_tree = conf.transitions, conf.rollout, conf.keep_tree
        self.prior, self.simulations, self.c, self.horizon = (float(conf.prior), int(conf.simulations),
                                                              float(conf.exploration), int(conf.horizon))
        self.seed = seed
        self.rng = random.Random(seed)

    def reset(self, knowledge: GridMap, start: Cell, goal: Cell) -> None:
        self.h, self.w = knowledge.shape
        self.goal = goal[1] * self.w + goal[0]
        self.succ = flat_successors(knowledge.shape)
        # every episode draws from the same stream: a world's run does not depend on the episodes before it
        self.rng = random.Random(self.seed)
        if self.belief is not None:
            if self.belief.shape != knowledge.shape:
                raise ValueError(f"map shape {knowledge.shape} differs from the belief set's {self.belief.shape}")
            n = len(self.belief)
            self.flat = self.belief.walls.reshape(n, -1)
            self.dist = self.belief.goal_distances(goal).reshape(n, -1).tolist()
            self._lists: dict[int, list[int]] = {}
        self._world = -1  # the world index of the simulation under way (transitions=worlds)
        self._next: tuple[_Node, int] | None = None  # (last root, action taken), for keep_tree

    def decide(self, knowledge: GridMap, cell: Cell) -> Decision:
        base = [(1 if v == WALL else 0 if v else -1) for v in knowledge.cells.reshape(-1).tolist()]
        v0 = cell[1] * self.w + cell[0]
        root = None
        if self.keep_tree and self._next is not None:  # POMCP's reuse: the subtree of what happened
            last, taken = self._next
            root = last.kids[taken].get(v0)
        root = root or _Node()
        if all(s < 0 or base[s] == 1 for s in self.succ[v0]):
            raise NoPathError(f"every move from {cell} is blocked")
        if self.rollout == "shortest" and self.transitions == "attempt":
            self._togo = self._expected_distances(base)  # the same for every simulation of this decision
        draw = self._sampler(knowledge) if self.transitions == "worlds" else (lambda: base[:])
        for _ in range(self.simulations):
            self._simulate(root, v0, draw(), 0)
        # act greedily on the mean cost among tried moves that are not known to bump (a known wall or the
        # map's edge is no move: ink.planners.base.check_decision); simulate on until one of them is tried
        moves = [a for a in range(4) if self.succ[v0][a] >= 0 and base[self.succ[v0][a]] != 1]
        while not any(root.n[a] for a in moves):
            self._simulate(root, v0, draw(), 0)
        choices = [a for a in moves if root.n[a] > 0]
        a = min(choices, key=lambda i: root.q[i])
        self._next = (root, a)
        nxt = self.succ[v0][a]
        return Decision((nxt % self.w, nxt // self.w), None, float(root.q[a]), self.simulations)

    def _sampler(self, knowledge: GridMap):
        """A draw of one world consistent with the map, by prior weight (root sampling): its cells
        as 0 / 1, and its index kept for the shortest-path rollout."""
        assert self.belief is not None
        idx = np.flatnonzero(self.belief.consistent_with(knowledge))
        if not len(idx):
            raise NoPathError("no world of the belief set is consistent with the knowledge map: the prior does not "
                              "hold this maze (a wall or an opening it never has)")
        cum = list(accumulate(self.belief.masses[idx].tolist()))
        rand, worlds = self.rng.random, idx.tolist()

        def draw() -> list[int]:
            w = worlds[min(bisect_right(cum, rand() * cum[-1]), len(worlds) - 1)]
            self._world = w
            if w not in self._lists:
                self._lists[w] = self.flat[w].astype(int).tolist()
            return self._lists[w][:]

        return draw

    # -- one simulation -----------------------------------------------------------------------
    def _wall(self, world: list[int], c: int) -> bool:
        if c < 0:
            return True
        v = world[c]
        if v < 0:
            if self.transitions == "attempt":  # this attempt only; the cell stays unknown
                return self.rng.random() >= self.prior
            v = world[c] = 0 if self.rng.random() < self.prior else 1
        return v == 1

    def _simulate(self, node: _Node, v: int, world: list[int], depth: int) -> float:
        if v == self.goal:
            return 0.0
        if depth >= self.horizon:
            return float(self.horizon)
        if node.visits == 0:
            node.visits = 1
            return self._rollout(v, world, depth)
        node.visits += 1
        log_n = math.log(node.visits)
        best, best_score = 0, math.inf
        for a in range(4):
            if node.n[a] == 0:
                best = a
                break
            score = node.q[a] - self.c * math.sqrt(log_n / node.n[a])
            if score < best_score:
                best, best_score = a, score
        a = best
        target = self.succ[v][a]
        nxt = v if self._wall(world, target) else target
        child = node.kids[a].get(nxt)
        if child is None:
            child = node.kids[a][nxt] = _Node()
        cost = 1.0 + self._simulate(child, nxt, world, depth + 1)
        node.n[a] += 1
        node.q[a] += (cost - node.q[a]) / node.n[a]
        return cost

    def _rollout(self, v: int, world: list[int], depth: int) -> float:
        """Uniformly random actions for up to ``horizon`` steps from the leaf; a rollout that does
        not reach the goal costs the full horizon (so a deep leaf's failure is not cheaper).
        ``rollout="shortest"``: the cost of a shortest path in the sampled world instead (capped
        at the horizon)."""
        if self.rollout == "shortest":
            if self.transitions == "attempt":
                return min(float(self.horizon), self._togo[v])
            if self.transitions == "worlds":
                return min(float(self.horizon), float(self.dist[self._world][v]))
            return min(float(self.horizon), self._sampled_distance(v, world))
        rand = self.rng.random
        succ, goal = self.succ, self.goal
        for steps in range(self.horizon):
            if v == goal:
                return float(steps)
            target = succ[v][int(rand() * 4)]
            if not self._wall(world, target):
                v = target
        return float(self.horizon)

    def _sampled_distance(self, v: int, world: list[int]) -> float:
        """Moves from ``v`` to the goal in the sampled world, drawing its unsampled cells (BFS)."""
        succ, goal, wall = self.succ, self.goal, self._wall
        seen = {v: 0}
        queue = deque([v])
        while queue:
            x = queue.popleft()
            if x == goal:
                return float(seen[x])
            for y in succ[x]:
                if y >= 0 and y not in seen and not wall(world, y):
                    seen[y] = seen[x] + 1
                    queue.append(y)
        return math.inf

    def _expected_distances(self, base: list[int]) -> list[float]:
        """Expected steps to the goal from every cell under attempt transitions when walking a
        cheapest path: a known free cell costs 1, an unknown one 1 / prior (retries until it
        succeeds), a known wall is impassable (Dijkstra from the goal)."""
        n = len(base)
        cost = [math.inf if b == 1 else 1.0 if b == 0 else 1.0 / self.prior for b in base]
        dist = [math.inf] * n
        dist[self.goal] = 0.0
        heap = [(0.0, self.goal)]
        while heap:
            d, x = heapq.heappop(heap)
            if d > dist[x]:
                continue
            for y in self.succ[x]:
                if y >= 0 and base[y] != 1:
                    nd = d + cost[x]  # entering x from y costs x's cost
                    if nd < dist[y]:
                        dist[y] = nd
                        heapq.heappush(heap, (nd, y))
        return dist
