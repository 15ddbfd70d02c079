"""The planner interface: every high-level planner proposes the next subgoal from the knowledge map.

Planners see only maps, cells, goals and belief sets: they never import envs, torch or MCAP.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from ink.core.grid import Cell, GridMap


@dataclass
class Decision:
    """A planner's proposal: the next cell to reach (a 4-neighbour of the current cell, or farther
    along its path under ``planner.subgoals=line_of_sight``), with the
    same typed facts from every planner (planning seconds are measured by the agent loop)."""

    subgoal: Cell
    belief_size: int | None = None  # worlds the planner reasoned over (None: it has no belief set)
    expected_cost: float | None = None  # the planner's own estimate of the steps from here to the goal
    work: int = 0  # this decision's search effort: nodes expanded (A*, D* Lite, exact) or iterations (BWTS, BAMCP)
    path: list[Cell] | None = None  # path planners: the planned path from the current cell to the goal
    strategy: str | None = None  # BWTS: the rollout strategy it follows, when it follows one
    crossed: list[Cell] | None = None  # a subgoal beyond the next cell (planner.subgoals): the cells the straight move crosses


class NoPathError(RuntimeError):
    """The goal cannot be reached on the current knowledge map."""


@runtime_checkable
class Planner(Protocol):
    name: str

    def reset(self, knowledge: GridMap, start: Cell, goal: Cell) -> None:
        """Start a new episode (a new start-goal pair) on ``knowledge``."""

    def decide(self, knowledge: GridMap, cell: Cell) -> Decision:
        """Propose the next subgoal from ``cell``; raise NoPathError if the goal is cut off.

        ``knowledge`` is the only way a planner learns of discoveries: incremental planners
        (D* Lite) diff it against what they last saw."""
