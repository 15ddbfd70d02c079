"""The InK loop, shared by the symbolic grid and the continuous mazes.

    planner.decide(map, cell) -> subgoal      (planners learn of discoveries through the map alone)
    lowlevel.execute(env, subgoal) -> states, monitor events, samples
    map.update(observations)
    emit(message)             (the agent knows nothing of MCAP: ``emit`` is any callable)

A goal always ends with an ``/episode`` message that tells the truth: an exception inside the goal
is recorded as ``error`` with its message (and re-raised), Ctrl-C / SIGTERM as ``interrupted``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from ink.core.grid import FREE, VALUE_NAMES, Cell, GridMap
from ink.envs import CellEnv, judges_its_goal
from ink.lowlevel.monitor import Event, Execution, observations
from ink.loop.outcome import Outcome, deferred_interrupts, raise_pending
from ink.planners.base import Decision, Executed, NoPathError, Planner, check_decision, notify
from ink.trace.messages import (
    EpisodeMsg,
    KnowledgeUpdate,
    Subgoal,
    flat_rounded,
)

Emit = Callable[[Any], None]


def discard(_: Any) -> None:
    """A sink that drops every message (benchmarks)."""


class LowLevel(Protocol):
    name: str

    def execute(self, env: Any, obs: np.ndarray, subgoal: Cell, known: GridMap | None = None,
                final: bool = True, target: tuple[float, float] | None = None) -> tuple[np.ndarray, Execution]:
        """Execute one subgoal; ``final``: it is the goal (a subgoal on the way may be handed over
        early); ``target``: a point in the subgoal's cell (knowledge-cell units) to drive to instead
        of its centre (``Decision.target``; a low level that moves by cells ignores it)."""


@dataclass
class GoalResult:
    """Outcome of one start-goal episode."""

    start: Cell
    goal: Cell
    outcome: str  # one of ink.loop.outcome.OUTCOMES
    steps: int  # high-level actions (subgoals) taken
    samples: int  # env steps used
    seconds: float  # wall clock, planning + execution
    planning_seconds: float
    path: list[Cell] = field(default_factory=list)

    @property
    def reached(self) -> bool:
        return self.outcome == Outcome.REACHED


@dataclass
class Tally:
    """An episode as it goes; :func:`episode` records how it ended, whatever happens."""

    outcome: str = Outcome.RUNNING
    message: str = ""
    steps: int = 0
    samples: int = 0
    seconds: float = 0.0


def write_whole(emit: Emit, msg: Any, written: list[Any]) -> None:
    """Emit one record, appended to ``written`` once it is out, whenever a Ctrl-C or SIGTERM comes:
    one that comes while it is written is noted (the next :func:`raise_pending` raises it), one
    that came just before is raised once the record is written."""
    try:
        with deferred_interrupts():
            emit(msg)
            written.append(msg)
    except KeyboardInterrupt:
        if not written or written[-1] is not msg:  # it came before the record began: write it now
            with deferred_interrupts():
                emit(msg)
                written.append(msg)
        raise


@contextmanager
def episode(emit: Emit, clock: Callable[[], int], start: Cell, goal: Cell, goal_index: int,
            shape: tuple[int, int]) -> Iterator[Tally]:
    """The ``/episode`` records of one goal: ``running`` at the start, and at the end the truth: the
    loop's own outcome, or ``interrupted`` (Ctrl-C / SIGTERM) or ``error`` (an exception, re-raised).
    ``clock()`` is the trace step now (the loop's sample counter). A goal whose start record is
    written gets its end record whenever a signal comes (both are written whole, see
    :func:`write_whole`)."""
    tally, t0, written = Tally(), time.perf_counter(), []
    try:
        write_whole(emit, EpisodeMsg(clock(), list(start), list(goal), Outcome.RUNNING, 0, 0, 0.0, goal_index,
                                     list(shape)), written)
        raise_pending()  # one that came while the start record was written
        yield tally
    except KeyboardInterrupt as exc:
        tally.outcome, tally.message = Outcome.INTERRUPTED, f"interrupted ({exc or 'SIGINT'})"
        raise
    except Exception as exc:
        tally.outcome, tally.message = Outcome.ERROR, f"{type(exc).__name__}: {exc}"
        raise
    finally:
        if written:  # the goal began in the trace: it ends there
            tally.seconds = time.perf_counter() - t0
            write_whole(emit, EpisodeMsg(clock(), list(start), list(goal), tally.outcome, tally.steps, tally.samples,
                                         tally.seconds, goal_index, list(shape), tally.message), written)


class Agent:
    """Runs goals in an env with a planner and a low level, keeping the knowledge map between goals."""

    def __init__(self, env: CellEnv, planner: Planner, lowlevel: LowLevel, knowledge: GridMap,
                 emit: Emit = discard, step_cap: int | None = None) -> None:
        self.env, self.planner, self.lowlevel, self.knowledge = env, planner, lowlevel, knowledge
        self.emit = emit
        h, w = knowledge.shape
        self.step_cap = step_cap if step_cap is not None else 10 * h * w
        self.t = 0  # global sample counter: the trace's step index
        self._path: list[Cell] = []  # the last planned path recorded

    def run_goal(self, obs: np.ndarray, goal: Cell, goal_index: int = 0) -> tuple[np.ndarray, GoalResult]:
        env, planner, knowledge, emit = self.env, self.planner, self.knowledge, self.emit
        cell = start = env.cell_of(obs)
        planning, path = 0.0, [cell]
        self._path = []
        # an env that judges its goal itself (OGBench's): being in the goal cell is not enough, the
        # goal's last leg has to end with the env's success
        own_test = judges_its_goal(env)
        with episode(emit, lambda: self.t, start, goal, goal_index, knowledge.shape) as ep:
            self._learn([(cell, FREE)])
            planner.reset(knowledge, cell, goal)
            arrived = cell == goal and not own_test
            while not arrived:
                raise_pending()  # a Ctrl-C or SIGTERM whose exception was lost in C code stops here
                if ep.steps >= self.step_cap:
                    ep.outcome, ep.message = Outcome.STEP_CAP, f"{self.step_cap} high-level actions without reaching the goal"
                    break
                t0 = time.perf_counter()
                if cell == goal:  # in the goal cell short of the env's own success (a bump, a stall): the last leg again
                    decision = Decision(goal, None, 0.0, 0)
                else:
                    try:
                        decision = planner.decide(knowledge, cell)
                    except NoPathError as exc:
                        ep.outcome, ep.message = Outcome.NO_PATH, str(exc)
                        break
                    decision = check_decision(planner.name, knowledge, cell, decision)  # a plug-in's bug is named, never executed
                seconds = time.perf_counter() - t0
                planning += seconds
                obs, ex = self.lowlevel.execute(env, obs, decision.subgoal, knowledge, final=decision.subgoal == goal,
                                                target=decision.target)
                emit(subgoal_message(self.t, goal_index, ep.steps, cell, decision, planner.name, seconds,
                                     self._new_path(cell, decision.path), ex))
                self.t += max(ex.samples, 1)
                ep.samples += ex.samples
                ep.steps += 1
                if decision.subgoal != cell:  # (the planner chose it; the last leg again was not its choice)
                    notify(planner, Executed.of(decision.subgoal, ex.cell, ex.events))
                self._learn(observations(ex))
                cell = ex.cell
                path.append(cell)
                arrived = cell == goal and (not own_test or ex.reached)
                if any(e.kind == Event.FAILED for e in ex.events):
                    ep.outcome, ep.message = Outcome.FAILED, f"the low level cannot go on at {cell} (monitor: failed)"
                    break
            else:
                ep.outcome = Outcome.REACHED
        return obs, GoalResult(start, goal, ep.outcome, ep.steps, ep.samples, ep.seconds, planning, path)

    def _new_path(self, cell: Cell, path: list[Cell] | None) -> list[list[int]] | None:
        """The planned path when it changed (None when it is the rest of the last one recorded)."""
        if path is None:
            return None
        prev = self._path
        if cell in prev and prev[prev.index(cell):] == path:
            return None
        self._path = list(path)
        return [list(c) for c in path]

    def _learn(self, obs: list[tuple[Cell, int]]) -> None:
        for c, v in obs:
            if self.knowledge.in_bounds(c) and self.knowledge.set(c, v):
                self.emit(KnowledgeUpdate(self.t, list(c), VALUE_NAMES[v]))


def subgoal_message(step: int, goal_index: int, index: int, cell: Cell, decision: Decision, planner: str,
                    seconds: float, path: list[list[int]] | None, ex: Execution) -> Subgoal:
    """The trace record of one high-level step: the decision made at ``step`` and its execution."""
    extras = ex.extras[0] if ex.extras else {}
    flat = {k: flat_rounded([e[k] for e in ex.extras]) for k in ("orientation", "joints") if k in extras}
    return Subgoal(step, goal_index, index, list(cell), list(decision.subgoal), planner, seconds, list(ex.cell),
                   list(ex.events), flat_rounded(ex.positions),
                   decision.belief_size, decision.expected_cost, decision.work, path, decision.strategy,
                   flat.get("orientation"), flat.get("joints"),
                   None if decision.crossed is None else [list(c) for c in decision.crossed],
                   None if decision.target is None else [round(float(v), 6) for v in decision.target])
