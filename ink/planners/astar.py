"""A* replanning from scratch on the current knowledge (unknown cells assumed free)."""

from __future__ import annotations

from ink.config import PathPlannerConf
from ink.core.grid import WALL, Cell, GridMap, tie_order
from ink.core.search import astar
from ink.planners.base import Decision, NoPathError


class AStarPlanner:
    """Optimistic A*: every decision replans on the knowledge map; the first move is the subgoal."""

    name = "astar"

    def __init__(self, conf: PathPlannerConf) -> None:
        self.order = tie_order(conf.tie)
        self.goal: Cell = (0, 0)
        self.expanded = 0

    def reset(self, knowledge: GridMap, start: Cell, goal: Cell) -> None:
        self.goal = goal
        self.expanded = 0

    def decide(self, knowledge: GridMap, cell: Cell) -> Decision:
        result = astar(knowledge.cells != WALL, cell, self.goal, self.order)
        self.expanded += result.expanded
        if not result.path:
            raise NoPathError(f"no path from {cell} to the goal {self.goal} on the current map")
        nxt = result.path[1] if len(result.path) > 1 else cell
        return Decision(nxt, None, float(result.cost), int(result.expanded), list(result.path))
