"""The grid env's low level: a subgoal (a neighbouring cell) is one action; a subgoal farther away
(``planner.subgoals=line_of_sight`` on the symbolic abstraction of a maze, in ``replay compare``) is
the 4-connected walk through the cells its straight move crosses, one action a cell, stopped by
the first bump."""

from __future__ import annotations

import numpy as np

from ink.core.grid import Cell, GridMap, action_between, manhattan
from ink.core.search import astar
from ink.core.sight import swept_cells
from ink.envs.gridworld import GridEnv
from ink.lowlevel.monitor import Event, Execution, MonitorEvent


class DiscreteMove:
    """Execute a subgoal in a :class:`GridEnv`, one step a cell; a bump is the monitor's wall event."""

    name = "discrete"

    def execute(self, env: GridEnv, obs: np.ndarray, subgoal: Cell, known: GridMap | None = None,
                final: bool = True, target: tuple[float, float] | None = None) -> tuple[np.ndarray, Execution]:
        cell = env.cell_of(obs)
        route = [subgoal] if manhattan(cell, subgoal) == 1 else straight_route(cell, subgoal, env.walls.shape)
        states, passed = [], []
        for nxt in route:
            obs, _, _, _, info = env.step(action_between(env.cell_of(obs), nxt))
            states.append(obs.astype(float))
            if info["bumped"]:
                return obs, Execution(env.cell_of(obs), [MonitorEvent(Event.BUMP, nxt)], states, len(states), passed)
            passed.append(env.cell_of(obs))
        return obs, Execution(env.cell_of(obs), [MonitorEvent(Event.REACHED, subgoal)], states, len(states), passed)


def straight_route(a: Cell, b: Cell, shape: tuple[int, int]) -> list[Cell]:
    """The cells after ``a`` of a shortest 4-connected walk to ``b`` through the cells a straight
    move from ``a`` to ``b`` crosses."""
    passable = np.zeros(shape, dtype=bool)
    for x, y in swept_cells(a, b, 0.0, shape):
        passable[y, x] = True
    return list(astar(passable, a, b).path[1:])
