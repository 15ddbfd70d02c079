"""The monitor: what execution reveals, as events, and the knowledge updates those events imply."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ink.core.grid import FREE, WALL, Cell
from ink.trace.messages import Event, MonitorEvent  # the one event type (the trace records it as it is)


@dataclass
class Execution:
    """What one low-level execution toward a subgoal produced."""

    cell: Cell  # the cell the agent ended in
    events: list[MonitorEvent]
    positions: list[np.ndarray] = field(default_factory=list)  # low-level states visited
    samples: int = 0  # env steps used
    passed: list[Cell] = field(default_factory=list)  # cells the agent stood in
    extras: list[dict] = field(default_factory=list)  # per state: orientation / joints (the ant)

    @property
    def reached(self) -> bool:
        return any(e.kind == Event.REACHED for e in self.events)


def observations(execution: Execution) -> list[tuple[Cell, int]]:
    """Knowledge updates implied by an execution: cells passed through are free, bumps are walls.

    A stall or a timeout is reported (an event, in the trace) but teaches nothing about the map:
    every env here senses contact, and a slow or clumsy low level (the ant) must not turn free
    cells into walls. The planner simply proposes the subgoal again, within the step cap.
    """
    obs: list[tuple[Cell, int]] = [(c, FREE) for c in dict.fromkeys(execution.passed)]
    obs += [(e.cell, WALL) for e in execution.events if e.kind == Event.BUMP]
    return obs
