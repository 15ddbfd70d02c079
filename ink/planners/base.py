"""The planner interface: every high-level planner proposes the next subgoal from the knowledge map.

Planners see only maps, cells, goals and belief sets: they never import envs, torch or MCAP.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

from ink.grid import Cell, GridMap


@dataclass
class Decision:
    """A planner's proposal: the next cell to reach (a 4-neighbour of the current cell).

    ``belief_size`` is the number of worlds the planner reasoned over (None if it has no belief
    set); ``stats`` holds planner-specific counters (expansions, iterations, seconds, ...).
    """

    subgoal: Cell
    belief_size: int | None = None
    stats: dict[str, Any] = field(default_factory=dict)


class NoPathError(RuntimeError):
    """The goal cannot be reached on the current knowledge map."""


@runtime_checkable
class Planner(Protocol):
    name: str

    def reset(self, knowledge: GridMap, start: Cell, goal: Cell) -> None:
        """Start a new episode (a new start-goal pair) on ``knowledge``."""

    def decide(self, knowledge: GridMap, cell: Cell) -> Decision:
        """Propose the next subgoal from ``cell``; raise NoPathError if the goal is cut off."""

    def observe(self, cell: Cell, value: int) -> None:
        """Be told that ``cell`` was found to be ``value`` (FREE / WALL); incremental planners update."""
