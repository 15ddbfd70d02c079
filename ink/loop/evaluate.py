"""The paper's measure: expected number of steps of a planner, averaged over every world of a belief set."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ink.core.belief import BeliefSet
from ink.core.grid import Cell, GridMap
from ink.envs.gridworld import GridEnv
from ink.loop.agent import Agent, Emit, discard
from ink.loop.outcome import Outcome
from ink.lowlevel.discrete import DiscreteMove
from ink.planners.base import Planner


@dataclass
class WorldResult:
    label: str
    steps: int
    outcome: str
    seconds: float  # planning wall-clock for this world


@dataclass
class Evaluation:
    planner: str
    worlds: list[WorldResult]

    @property
    def steps(self) -> np.ndarray:
        return np.array([w.steps for w in self.worlds], dtype=float)

    @property
    def mean_steps(self) -> float:
        return float(self.steps.mean())

    @property
    def seconds_per_world(self) -> float:
        return float(np.mean([w.seconds for w in self.worlds]))

    @property
    def all_reached(self) -> bool:
        return all(w.outcome == Outcome.REACHED for w in self.worlds)


def run_world(planner: Planner, walls: np.ndarray, start: Cell, goal: Cell,
              step_cap: int | None = None, emit: Emit = discard) -> tuple[int, str, float]:
    """Run ``planner`` from no prior map in one true world with bump sensing (the symbolic simulator).

    Returns (steps, outcome, planning seconds); the episode ends as ``step_cap`` (failed) after
    ``step_cap`` actions (default 10 x cells) rather than looping forever.
    """
    env = GridEnv(walls, start, goal)
    obs, _ = env.reset()
    agent = Agent(env, planner, DiscreteMove(), GridMap.unknown(env.grid_shape), emit, step_cap)
    _, result = agent.run_goal(obs, goal)
    return result.steps, result.outcome, result.planning_seconds


def evaluate(planner: Planner, belief: BeliefSet, start: Cell = (0, 0), goal: Cell = (9, 9),
             step_cap: int | None = None, progress: bool = False) -> Evaluation:
    """Run ``planner`` once in every world of ``belief`` (the same planner object: planners that
    cache work across episodes, like BWTS, may reuse it) and collect per-world results."""
    belief.check_solvable(start, goal)
    rows = []
    it = range(len(belief))
    if progress:
        from tqdm import tqdm

        it = tqdm(it, desc=f"{planner.name}", unit="world", leave=False)
    for i in it:
        t0 = time.perf_counter()
        steps, outcome, _ = run_world(planner, belief.walls[i], start, goal, step_cap)
        rows.append(WorldResult(belief.labels[i], steps, outcome, time.perf_counter() - t0))
    return Evaluation(planner.name, rows)
