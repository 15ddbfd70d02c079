"""D* Lite (Koenig & Likhachev, 2002): incremental replanning on the knowledge map.

The search runs backwards from the goal, so when a wall is discovered only the vertices whose
distance actually changes are re-expanded. Unknown cells are assumed free (optimistic).

Tie-breaking: among the successors minimising ``c(s, s') + g(s')`` the first in the tie order
wins; the default ``"URDL"`` (up, right, down, left) is the order the benchmark reports.
"""

from __future__ import annotations

import heapq

import numpy as np

from ink.config import PathPlannerConf
from ink.core.grid import WALL, Cell, GridMap, manhattan, step, tie_order
from ink.planners.base import Decision, NoPathError

INF = float("inf")
Key = tuple[float, float]


class DStarLite:
    """D* Lite over a 4-connected unit-cost grid; ``expanded`` counts vertex expansions."""

    name = "dstar"

    def __init__(self, conf: PathPlannerConf) -> None:
        self.order = tie_order(conf.tie)
        self.expanded = 0

    # -- planner interface ---------------------------------------------------------------------
    def reset(self, knowledge: GridMap, start: Cell, goal: Cell) -> None:
        self.h, self.w = knowledge.shape
        self.walls = knowledge.cells == WALL
        self.goal, self.start, self.last = goal, start, start
        self.g: dict[Cell, float] = {}
        self.rhs: dict[Cell, float] = {goal: 0.0}
        self.km = 0.0
        self.open: dict[Cell, Key] = {}
        self.heap: list[tuple[Key, Cell]] = []
        self.expanded = self.reported = 0
        self._path: list[Cell] = []
        self._push(goal, (float(manhattan(start, goal)), 0.0))
        self._compute()

    def decide(self, knowledge: GridMap, cell: Cell) -> Decision:
        self.start = cell
        new_walls = np.argwhere((knowledge.cells == WALL) & ~self.walls)
        if len(new_walls):
            self.km += manhattan(self.last, cell)
            self.last = cell
            for y, x in new_walls:
                self.walls[y, x] = True
                c = (int(x), int(y))
                self._update(c)
                for n in self._neighbours(c):
                    self._update(n)
        self._compute()
        if self._g(cell) == INF:
            raise NoPathError(f"no path from {cell} to the goal {self.goal} on the current map")
        work, self.reported = self.expanded - self.reported, self.expanded  # the first decision counts reset's search
        if len(new_walls) or cell not in self._path:
            self._path = self.path(cell)  # replanned: the greedy descent anew
        path = self._path[self._path.index(cell):]
        return Decision(path[1] if len(path) > 1 else cell, None, float(self._g(cell)), work, path)

    # -- queries -------------------------------------------------------------------------------
    def path_cost(self) -> float:
        return self._g(self.start)

    def path(self, cell: Cell) -> list[Cell]:
        """The planned path from ``cell`` to the goal (greedy descent of g, as the agent would walk it)."""
        out = [cell]
        while out[-1] != self.goal and len(out) <= self._g(cell):
            out.append(self.next_cell(out[-1]))
        return out

    def next_cell(self, cell: Cell) -> Cell:
        if cell == self.goal:
            return cell
        best, best_cost = cell, INF
        for a in self.order:
            n = step(cell, a)
            cost = self._cost(cell, n) + self._g(n)
            if cost < best_cost:
                best, best_cost = n, cost
        return best

    # -- internals -----------------------------------------------------------------------------
    def _g(self, c: Cell) -> float:
        return self.g.get(c, INF)

    def _rhs(self, c: Cell) -> float:
        return self.rhs.get(c, INF)

    def _blocked(self, c: Cell) -> bool:
        return not (0 <= c[0] < self.w and 0 <= c[1] < self.h) or bool(self.walls[c[1], c[0]])

    def _cost(self, a: Cell, b: Cell) -> float:
        return INF if self._blocked(a) or self._blocked(b) else 1.0

    def _neighbours(self, c: Cell) -> list[Cell]:
        return [n for n in (step(c, a) for a in range(4)) if 0 <= n[0] < self.w and 0 <= n[1] < self.h]

    def _key(self, c: Cell) -> Key:
        m = min(self._g(c), self._rhs(c))
        return (m + manhattan(self.start, c) + self.km, m)

    def _push(self, c: Cell, key: Key) -> None:
        self.open[c] = key
        heapq.heappush(self.heap, (key, c))

    def _top(self) -> tuple[Key, Cell] | None:
        while self.heap:
            key, c = self.heap[0]
            if self.open.get(c) == key:
                return key, c
            heapq.heappop(self.heap)
        return None

    def _update(self, u: Cell) -> None:
        if u != self.goal:
            self.rhs[u] = min((self._cost(u, s) + self._g(s) for s in self._neighbours(u)), default=INF)
        self.open.pop(u, None)
        if self._g(u) != self._rhs(u):
            self._push(u, self._key(u))

    def _compute(self) -> None:
        while True:
            top = self._top()
            if top is None:
                return
            k_old, u = top
            if not (k_old < self._key(self.start) or self._rhs(self.start) != self._g(self.start)):
                return
            k_new = self._key(u)
            if k_old < k_new:
                self._push(u, k_new)
                continue
            heapq.heappop(self.heap)
            del self.open[u]
            self.expanded += 1
            if self._g(u) > self._rhs(u):
                self.g[u] = self._rhs(u)
                for s in self._neighbours(u):
                    self._update(s)
            else:
                self.g[u] = INF
                for s in self._neighbours(u) + [u]:
                    self._update(s)
