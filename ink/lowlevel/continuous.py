"""Continuous low level: drive a controller toward a subgoal cell's centre under the monitor.

The execution ends when the agent is within ``radius`` (in knowledge-map cells) of the centre
(``reached``), or the monitor fires: contact with a wall (``bump`` at the wall's cell, from the
env's ``info["collision"]``: the point env's geometry or MuJoCo contacts), no progress for
``stall_steps`` steps (``stalled``), ``budget`` steps (``timeout``), or the agent can no longer
move (``failed``: the ant flipped over), which ends the goal as failed.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from ink.grid import Cell
from ink.monitor import Execution, MonitorEvent


class Controller(Protocol):
    name: str

    def act(self, obs: np.ndarray, target: np.ndarray) -> np.ndarray:
        """An action that moves the agent from ``obs`` toward the world position ``target``."""


class ScriptedController:
    """Straight line to the target (point envs only; the explicit ``lowlevel=scripted`` option)."""

    name = "scripted"

    def __init__(self, gain: float = 1.0, damping: float = 0.0) -> None:
        self.gain, self.damping = gain, damping

    def act(self, obs: np.ndarray, target: np.ndarray) -> np.ndarray:
        pos = np.asarray(obs[:2], dtype=np.float64)
        a = self.gain * (target - pos)
        if self.damping and len(obs) >= 4:  # PointMaze: obs holds the velocity after the position
            a = a - self.damping * np.asarray(obs[2:4])
        return np.clip(a, -1.0, 1.0)


class MonitoredExecutor:
    """Executes one subgoal with a controller; the monitor's reports become the Execution's events."""

    def __init__(self, controller: Controller, radius: float = 0.25, stall_steps: int = 30,
                 budget: int = 200, min_progress: float = 0.02) -> None:
        self.controller = controller
        self.name = controller.name
        self.radius, self.stall_steps, self.budget, self.min_progress = radius, stall_steps, budget, min_progress

    def execute(self, env: Any, obs: np.ndarray, subgoal: Cell) -> tuple[np.ndarray, Execution]:
        ab = env.abstraction
        target = ab.center(subgoal)
        radius = self.radius * ab.cell_size
        positions, extras, passed = [], [], []
        best = float(np.linalg.norm(env.position(obs) - target))
        since_progress = 0
        event = MonitorEvent("timeout", subgoal)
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
                event = MonitorEvent("reached", subgoal)
                break
            if info.get("collision") is not None:
                event = MonitorEvent("bump", tuple(info["collision"]))
                break
            if hasattr(env, "flipped") and env.flipped(obs):
                event = MonitorEvent("failed", subgoal)  # the ant is on its back: it cannot go on
                break
            if dist < best - self.min_progress * ab.cell_size:
                best, since_progress = dist, 0
            else:
                since_progress += 1
                if since_progress >= self.stall_steps:
                    event = MonitorEvent("stalled", subgoal)
                    break
        end = ab.cell_of(env.position(obs))
        return obs, Execution(end, [event], positions, len(positions), passed, extras)
