"""The grid env's low level: a subgoal (a neighbouring cell) is one action."""

from __future__ import annotations

import numpy as np

from ink.core.grid import Cell, GridMap, action_between
from ink.envs.gridworld import GridEnv
from ink.lowlevel.monitor import Event, Execution, MonitorEvent


class DiscreteMove:
    """Execute a subgoal in a :class:`GridEnv` with one step; a bump is the monitor's wall event."""

    name = "discrete"

    def execute(self, env: GridEnv, obs: np.ndarray, subgoal: Cell,
                known: GridMap | None = None) -> tuple[np.ndarray, Execution]:
        cell = env.cell_of(obs)
        obs, _, _, _, info = env.step(action_between(cell, subgoal))
        end = env.cell_of(obs)
        if info["bumped"]:
            event = MonitorEvent(Event.BUMP, subgoal)
            passed = []
        else:
            event = MonitorEvent(Event.REACHED, subgoal)
            passed = [end]
        return obs, Execution(end, [event], [obs.astype(float)], 1, passed)
