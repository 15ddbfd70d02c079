"""The planner interface: every high-level planner proposes the next subgoal from the knowledge map.

Planners see only maps, cells, goals and belief sets: they never import envs, torch or MCAP.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Protocol, runtime_checkable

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
    target: tuple[float, float] | None = None  # a point in the subgoal's cell to drive to instead of its centre
    #   (knowledge-cell units: cell (x, y) spans [x, x + 1] x [y, y + 1]; planner.subgoals=polyline); continuous envs only


@dataclass(frozen=True)
class Task:
    """What the factory tells a planner's ``build`` about the run it plans for (a plug-in's too).

    Cells are knowledge-map cells ``(x, y)``; ``reach`` is how far (knowledge cells) the low level
    goes in one straight move (1 on the grid). ``prior()`` is the belief set that the schema's
    ``belief`` field names (h, v, hv, w3, ..., or a prior file) on this map's grid, built on first
    call and refused with a clear error when its grid differs; planners without priors never call it."""

    env: str  # the env's name (grid, pointenv, pointmaze, antmaze, or a plug-in's); BWTS takes a line-wall prior as a restart off the grid
    shape: tuple[int, int]  # the knowledge map's (rows, columns)
    start: Cell
    goal: Cell
    seed: int  # the run's planner seed (ink.build.Seeds): a seeded planner draws from it alone
    reach: float = 1.0
    prior: Callable[[], Any] = field(default=lambda: None, repr=False)  # the named prior BeliefSet
    progress: Callable[[str, int], Callable[[int, int], None]] | None = field(default=None, repr=False)  # a bar for long searches


@dataclass(frozen=True)
class Executed:
    """What the low level did with the last subgoal: what a planner's optional ``observe`` hook is
    told after every execution (before the map's updates from it are read at the next decision)."""

    subgoal: Cell
    cell: Cell  # where the execution left the agent
    events: tuple[str, ...] = ()  # the monitor's event kinds (bump, stall, timeout, failed, ...)

    @classmethod
    def of(cls, subgoal: Any, cell: Any, events: Any) -> "Executed":
        """From a subgoal, an end cell and monitor events (MonitorEvents, live or recorded)."""
        return cls(tuple(subgoal), tuple(cell), tuple(str(e.kind) for e in events))

    @property
    def arrived(self) -> bool:
        return tuple(self.cell) == tuple(self.subgoal)


def notify(planner: Any, executed: Executed) -> None:
    """Tell ``planner`` what its last subgoal's execution did, if it has an ``observe(executed)``
    hook (optional: a planner that learns only from the map needs none)."""
    observe = getattr(planner, "observe", None)
    if observe is not None:
        observe(executed)


class NoPathError(RuntimeError):
    """The goal cannot be reached on the current knowledge map."""


class PlannerError(RuntimeError):
    """A planner broke the interface (a subgoal that is no move from the cell): a bug in the planner,
    reported with its name, never recorded or compared as if it were a decision."""


def _plain(name: str, fld: str, value: Any, kind: str) -> Any:
    """A Decision field as plain Python (numpy's integers and floats are welcome: a planner's arrays
    give them), or :class:`PlannerError` naming the planner and the field."""
    import operator

    try:
        if value is None and kind != "cell":
            return None
        if kind == "cell":
            x, y = value
            return (operator.index(x), operator.index(y))
        if kind == "cells":
            return [_plain(name, fld, c, "cell") for c in value]
        if kind == "int":
            return operator.index(value)
        if kind == "float":
            return float(value)
        if kind == "point":
            x, y = value
            return (float(x), float(y))
        return str(value)
    except PlannerError:
        raise
    except (TypeError, ValueError):
        raise PlannerError(f"planner {name} returned Decision.{fld}={value!r}: expected {KIND_WORDS[kind]}") from None


#: what a value of each kind is, for the error that names a wrong one
KIND_WORDS = {"cell": "a cell (x, y) of integers", "cells": "a list of cells (x, y)", "int": "an integer",
              "float": "a number", "point": "a point (x, y)", "str": "a string"}
#: each Decision field's kind, for :func:`check_decision`
DECISION_FIELDS = {"subgoal": "cell", "belief_size": "int", "expected_cost": "float", "work": "int", "path": "cells",
                   "strategy": "str", "crossed": "cells", "target": "point"}


def check_decision(name: str, knowledge: GridMap, cell: Cell, decision: Any) -> Decision:
    """The decision as plain Python values (numpy's numbers converted), or :class:`PlannerError`
    naming the planner and the field, unless it is one the loop can execute from ``cell``: a
    :class:`Decision` whose subgoal is a 4-neighbour of ``cell`` on the map and not a known wall (or,
    for a straight move that names the cells it crosses, any cell on the map not known a wall)."""
    if not isinstance(decision, Decision):
        raise PlannerError(f"planner {name} returned {decision!r} from decide(); it must return an "
                           "ink.planners.base.Decision")
    decision = Decision(**{f: _plain(name, f, getattr(decision, f), kind) for f, kind in DECISION_FIELDS.items()})
    sub = decision.subgoal
    where = f"planner {name} proposed the subgoal {sub} from {cell}"
    if not knowledge.in_bounds(sub):
        raise PlannerError(f"{where}: outside the {knowledge.width}x{knowledge.height} map")
    if not knowledge.passable(sub):
        raise PlannerError(f"{where}: a known wall")
    if decision.crossed is None and abs(sub[0] - cell[0]) + abs(sub[1] - cell[1]) != 1:
        raise PlannerError(f"{where}: not a 4-neighbour (a farther subgoal must list the cells it crosses in "
                           "Decision.crossed)")
    return decision


@runtime_checkable
class Planner(Protocol):
    name: str

    def reset(self, knowledge: GridMap, start: Cell, goal: Cell) -> None:
        """Start a new episode (a new start-goal pair) on ``knowledge``."""

    def decide(self, knowledge: GridMap, cell: Cell) -> Decision:
        """Propose the next subgoal from ``cell``; raise NoPathError if the goal is cut off.

        ``knowledge`` is how a planner learns of discoveries: incremental planners (D* Lite) diff
        it against what they last saw. A planner may also define ``observe(executed: Executed)``,
        called after each execution with its end cell and monitor events (:func:`notify`)."""
