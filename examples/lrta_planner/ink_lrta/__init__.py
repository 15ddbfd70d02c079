"""LRTA* (Korf 1990) as an InK planner plug-in: no search at all, one look at the four neighbours.

Each cell holds a learned value h, first ``weight`` x its Manhattan distance to the goal. A decision
moves to the neighbour not known to be a wall with the least 1 + h, and raises the current cell's h
to that: a bump (the map learns a wall) makes the cell look costlier, so the agent is pushed out of
dead ends instead of remembering paths. It reaches every reachable goal, but not by shortest paths.
"""

from __future__ import annotations

from dataclasses import dataclass

from ink.config import ConfigError
from ink.core.grid import GridMap, manhattan, step, tie_order
from ink.planners.base import Decision, NoPathError, Task
from ink.plugins import PlannerPlugin


@dataclass
class LRTAConf:
    """planner=lrta's settings (planner.KEY=VALUE)."""

    name: str = "lrta"
    weight: float = 1.0  # the initial h is weight x Manhattan distance (1: admissible)
    tie: str = "URDL"  # the order in which neighbours of equal 1 + h are preferred
    keep: bool = True  # keep the learned values when the next goal is the same cell

    def __post_init__(self) -> None:
        if not 0 < self.weight <= 1:
            raise ConfigError(f"planner.weight: must be in (0, 1] (above 1 LRTA* may not learn true costs), got {self.weight}")
        if sorted(self.tie) != sorted("URDL"):
            raise ConfigError(f"planner.tie: {self.tie!r} is not an order of the letters U, R, D, L")


class LRTAPlanner:
    name = "lrta"

    def __init__(self, conf: LRTAConf, task: Task) -> None:
        self.conf, self.order = conf, tie_order(conf.tie)
        self.goal, self.h = task.goal, {}

    def reset(self, knowledge: GridMap, start, goal) -> None:
        if goal != self.goal or not self.conf.keep:
            self.h = {}
        self.goal = goal

    def value(self, cell) -> float:
        return self.h.get(cell, self.conf.weight * manhattan(cell, self.goal))

    def decide(self, knowledge: GridMap, cell) -> Decision:
        options = [(1 + self.value(n), rank, n) for rank, a in enumerate(self.order)
                   if knowledge.passable(n := step(cell, a))]
        if not options:
            raise NoPathError(f"every neighbour of {cell} is a known wall")
        cost, _, best = min(options)
        self.h[cell] = max(self.value(cell), cost)
        return Decision(best, expected_cost=cost, work=len(options))


PLUGIN = PlannerPlugin("lrta", LRTAConf, LRTAPlanner, "LRTA*: real-time, learned cell values, no search")
