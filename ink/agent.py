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
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol

import numpy as np

from ink.grid import FREE, VALUE_NAMES, Cell, GridMap
from ink.monitor import Execution, observations
from ink.planners.base import NoPathError, Planner
from ink.trace import BeliefSize, EpisodeMsg, KnowledgeUpdate, LowLevelState, MonitorEventMsg, Subgoal

Emit = Callable[[Any], None]


def discard(_: Any) -> None:
    """A sink that drops every message (benchmarks)."""


class LowLevel(Protocol):
    name: str

    def execute(self, env: Any, obs: np.ndarray, subgoal: Cell,
                known: GridMap | None = None) -> tuple[np.ndarray, Execution]: ...


@dataclass
class GoalResult:
    """Outcome of one start-goal episode."""

    start: Cell
    goal: Cell
    outcome: str  # one of ink.outcome.OUTCOMES
    steps: int  # high-level actions (subgoals) taken
    samples: int  # env steps used
    seconds: float  # wall clock, planning + execution
    planning_seconds: float
    path: list[Cell] = field(default_factory=list)

    @property
    def reached(self) -> bool:
        return self.outcome == "reached"


class Agent:
    """Runs goals in an env with a planner and a low level, keeping the knowledge map between goals."""

    def __init__(self, env: Any, planner: Planner, lowlevel: LowLevel, knowledge: GridMap,
                 emit: Emit = discard, step_cap: int | None = None) -> None:
        self.env, self.planner, self.lowlevel, self.knowledge = env, planner, lowlevel, knowledge
        self.emit = emit
        h, w = knowledge.shape
        self.step_cap = step_cap if step_cap is not None else 10 * h * w
        self.t = 0  # global sample counter: the trace's step index

    def run_goal(self, obs: np.ndarray, goal: Cell, goal_index: int = 0) -> tuple[np.ndarray, GoalResult]:
        env, planner, knowledge, emit = self.env, self.planner, self.knowledge, self.emit
        cell = start = env.cell_of(obs)
        emit(EpisodeMsg(self.t, list(start), list(goal), "running", 0, 0, 0.0, goal_index, list(knowledge.shape)))
        t_start, planning, steps, samples = time.perf_counter(), 0.0, 0, 0
        path = [cell]
        outcome, message = "running", ""
        try:
            self._learn([(cell, FREE)])
            planner.reset(knowledge, cell, goal)
            while cell != goal:
                if steps >= self.step_cap:
                    outcome, message = "step_cap", f"{self.step_cap} high-level actions without reaching the goal"
                    break
                t0 = time.perf_counter()
                try:
                    decision = planner.decide(knowledge, cell)
                except NoPathError as exc:
                    outcome, message = "no_path", str(exc)
                    break
                seconds = time.perf_counter() - t0
                planning += seconds
                emit(Subgoal(self.t, list(decision.subgoal), planner.name, goal_index, list(cell), seconds,
                             decision.expected_cost, decision.work))
                if decision.belief_size is not None:
                    emit(BeliefSize(self.t, int(decision.belief_size), planner.name))
                obs, ex = self.lowlevel.execute(env, obs, decision.subgoal, knowledge)
                for i, pos in enumerate(ex.positions):
                    extra = ex.extras[i] if i < len(ex.extras) else {}
                    emit(LowLevelState(self.t + i + 1, [float(v) for v in pos], list(env.cell_of(pos)), **extra))
                self.t += max(ex.samples, 1)
                samples += ex.samples
                steps += 1
                for e in ex.events:
                    emit(MonitorEventMsg(self.t, e.kind, list(e.cell)))
                self._learn(observations(ex))
                cell = ex.cell
                path.append(cell)
                if any(e.kind == "failed" for e in ex.events):
                    outcome, message = "failed", f"the low level cannot go on at {cell} (monitor: failed)"
                    break
            else:
                outcome = "reached"
        except KeyboardInterrupt as exc:
            outcome, message = "interrupted", f"interrupted ({exc or 'SIGINT'})"
            raise
        except Exception as exc:
            outcome, message = "error", f"{type(exc).__name__}: {exc}"
            raise
        finally:
            seconds = time.perf_counter() - t_start
            if outcome not in ("reached", "failed"):  # a low-level failure was emitted already
                emit(MonitorEventMsg(self.t, "failed", list(cell)))
            emit(EpisodeMsg(self.t, list(start), list(goal), outcome, steps, samples, seconds, goal_index,
                            list(knowledge.shape), message))
        return obs, GoalResult(start, goal, outcome, steps, samples, seconds, planning, path)

    def _learn(self, obs: list[tuple[Cell, int]]) -> None:
        for c, v in obs:
            if self.knowledge.in_bounds(c) and self.knowledge.set(c, v):
                self.emit(KnowledgeUpdate(self.t, list(c), VALUE_NAMES[v]))
