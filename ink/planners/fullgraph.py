"""The non-InK protocol (RGL-style graph methods): learn the whole abstract graph first, then plan.

Phase 1 explores with the same low level until the graph is complete: every free cell reachable
from the start has been visited and every edge to a neighbour tried (a neighbour is tried by
walking into it: it becomes free, or a bump makes it a wall), or until ``explore_budget``
decisions. The goal cell is left for last, so the exploration does not end the first episode by
stepping on it. Phase 2 walks shortest paths on the learned graph (unknown cells count as
walls; after an exploration cut short by its budget, as free where the graph has no path). The
"from scratch" cost of a first goal is phase 1 plus the way to it; later goals use the learned
graph ("after training"). Decisions of phase 1 carry ``strategy="explore"``.
"""

from __future__ import annotations

from collections import deque

from ink.config import FullGraphConf
from ink.core.grid import FREE, UNKNOWN, WALL, Cell, GridMap, step, tie_order
from ink.core.search import astar
from ink.planners.base import Decision, NoPathError


class FullGraphPlanner:
    name = "fullgraph"

    def __init__(self, conf: FullGraphConf) -> None:
        self.order = tie_order(conf.tie)
        self.explore_budget = conf.explore_budget
        self.explored = 0  # exploration decisions so far (over the whole run: the graph is kept)
        self.complete = False
        self.work = 0

    def reset(self, knowledge: GridMap, start: Cell, goal: Cell) -> None:
        self.goal = goal

    def decide(self, knowledge: GridMap, cell: Cell) -> Decision:
        if not self.complete and (self.explore_budget is None or self.explored < self.explore_budget):
            step = self._explore(knowledge, cell)
            if step is not None:
                self.explored += 1
                return Decision(step, None, None, self.work, strategy="explore")
        self.complete = True
        passable = knowledge.cells == FREE
        passable[self.goal[1], self.goal[0]] = knowledge[self.goal] != WALL  # the goal was kept for last
        result = astar(passable, cell, self.goal, self.order)
        if not result.path:  # an exploration cut short by its budget: plan optimistically beyond the graph
            result = astar(knowledge.cells != WALL, cell, self.goal, self.order)
        if not result.path:
            raise NoPathError(f"no path from {cell} to the goal {self.goal} on the learned graph")
        nxt = result.path[1] if len(result.path) > 1 else cell
        return Decision(nxt, None, float(result.cost), int(result.expanded), list(result.path))

    def _explore(self, knowledge: GridMap, cell: Cell) -> Cell | None:
        """The next step toward the nearest untried edge (breadth first over known-free cells,
        the goal cell kept for last), or None when the graph is complete."""
        h, w = knowledge.shape
        cells = knowledge.cells
        parent: dict[Cell, Cell | None] = {cell: None}
        queue = deque([cell])
        self.work = 0
        while queue:
            u = queue.popleft()
            self.work += 1
            for a in self.order:
                v = step(u, a)
                if not (0 <= v[0] < w and 0 <= v[1] < h) or v in parent or v == self.goal:
                    continue
                if cells[v[1], v[0]] == UNKNOWN:  # an untried edge u -> v: go to u, then try v
                    parent[v] = u
                    return self._first_step(parent, cell, v)
                if cells[v[1], v[0]] == FREE:
                    parent[v] = u
                    queue.append(v)
        return None

    @staticmethod
    def _first_step(parent: dict[Cell, Cell | None], start: Cell, target: Cell) -> Cell:
        step = target
        while parent[step] != start and parent[step] is not None:
            step = parent[step]  # type: ignore[assignment]
        return step


__all__ = ["FullGraphPlanner"]
