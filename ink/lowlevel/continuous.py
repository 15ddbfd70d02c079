"""Continuous low level: drive a controller toward a subgoal cell's centre under the monitor.

The execution ends when the agent is within ``radius`` (in knowledge-map cells) of the centre
(``reached``), or the monitor fires: contact with a wall not yet known to be one (``bump`` at the
wall's cell, from the env's ``info["collision"]``: the point env's geometry or MuJoCo contacts), no progress for
``stall_steps`` steps (``stalled``), ``budget`` steps (``timeout``), or the agent can no longer
move (``failed``: the env's ``failed(obs)``, e.g. the ant flipped over), which ends the goal as failed.
"""

from __future__ import annotations

from typing import Callable, Protocol

import numpy as np

from ink.core.grid import WALL, Cell, GridMap
from ink.envs import MazeEnv
from ink.lowlevel.monitor import Event, Execution, MonitorEvent


class Controller(Protocol):
    name: str
    trained_reach: float  # maze cells: the farthest target it is sent (planner.subgoals=line_of_sight)

    def start(self, obs: np.ndarray, target: np.ndarray) -> None:
        """A new execution toward the world position ``target`` begins (controllers with memory reset it)."""

    def act(self, obs: np.ndarray, target: np.ndarray) -> np.ndarray:
        """An action that moves the agent from ``obs`` toward the world position ``target``."""


class ScriptedController:
    """Straight line to the target (point envs only; the explicit ``lowlevel=scripted`` option):
    ``gain (target - position) - damping velocity``, the velocity read by the env's ``velocity``."""

    name = "scripted"

    def __init__(self, gain: float = 1.0, damping: float = 0.0,
                 velocity: Callable[[np.ndarray], np.ndarray] | None = None, reach: float = np.inf) -> None:
        """``reach``: maze cells, the farthest subgoal it is sent to (``lowlevel.reach``)."""
        if damping and velocity is None:
            raise ValueError("a damped scripted controller needs the env's velocity(obs)")
        self.gain, self.damping, self.velocity = gain, damping, velocity
        self.trained_reach = float(reach)

    def start(self, obs: np.ndarray, target: np.ndarray) -> None:
        pass

    def act(self, obs: np.ndarray, target: np.ndarray) -> np.ndarray:
        a = self.gain * (target - np.asarray(obs[:2], dtype=np.float64))
        if self.damping:
            a = a - self.damping * self.velocity(obs)  # type: ignore[misc]
        return np.clip(a, -1.0, 1.0)


class MonitoredExecutor:
    """Executes one subgoal with a controller; the monitor's reports become the Execution's events.

    It knows the env only through the protocol (``abstraction``, ``position``, ``controller_obs``,
    ``state_extras``, ``failed``, ``info["collision"]``); body-specific behaviour (the ant's
    recovery) lives in the controller (:mod:`ink.lowlevel.recovery`), so its steps are monitored
    like any other.
    """

    def __init__(self, controller: Controller, radius: float, stall_steps: int, budget: int,
                 min_progress: float) -> None:
        self.controller = controller
        self.name = controller.name
        self.radius, self.stall_steps, self.budget, self.min_progress = radius, stall_steps, budget, min_progress

    def execute(self, env: MazeEnv, obs: np.ndarray, subgoal: Cell,
                known: GridMap | None = None) -> tuple[np.ndarray, Execution]:
        """Drive toward ``subgoal``; with the knowledge map ``known``, brushing a wall that is already
        known (the ant's legs along a corridor side) is not news and does not end the execution."""
        return self.execute_to(env, obs, env.abstraction.center(subgoal), subgoal, known)

    def execute_to(self, env: MazeEnv, obs: np.ndarray, target: np.ndarray, subgoal: Cell,
                   known: GridMap | None = None) -> tuple[np.ndarray, Execution]:
        """Drive toward the world position ``target`` (``subgoal``: the cell its events name), e.g. a
        state waypoint of ``planner=sorb``; the same monitor as :meth:`execute`."""
        ab = env.abstraction
        target = np.asarray(target, dtype=np.float64)
        radius = self.radius * ab.cell_size
        self.controller.start(env.controller_obs(obs), target)
        positions, extras, passed = [], [], []
        best = float(np.linalg.norm(env.position(obs) - target))
        since_progress = 0
        event = MonitorEvent(Event.TIMEOUT, subgoal)
        for _ in range(self.budget):
            obs, _, _, _, info = env.step(self.controller.act(env.controller_obs(obs), target))
            pos = env.position(obs)
            positions.append(pos)
            extras.append(env.state_extras(obs))
            cell = ab.cell_of(pos)
            if not passed or passed[-1] != cell:
                passed.append(cell)
            dist = float(np.linalg.norm(pos - target))
            if dist <= radius:
                event = MonitorEvent(Event.REACHED, subgoal)
                break
            hit = info.get("collision")
            if hit is not None and (known is None or not known.in_bounds(tuple(hit)) or known[tuple(hit)] != WALL):
                event = MonitorEvent(Event.BUMP, tuple(hit))
                break
            if env.failed(obs):
                event = MonitorEvent(Event.FAILED, subgoal)  # e.g. the ant is on its back: it cannot go on
                break
            if dist < best - self.min_progress * ab.cell_size:
                best, since_progress = dist, 0
            else:
                since_progress += 1
                if since_progress >= self.stall_steps:
                    event = MonitorEvent(Event.STALLED, subgoal)
                    break
        end = ab.cell_of(env.position(obs))
        return obs, Execution(end, [event], positions, len(positions), passed, extras)
