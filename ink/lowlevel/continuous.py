"""Continuous low level: drive a controller toward a subgoal cell's centre under the monitor.

The execution ends when the agent is within ``radius`` (in knowledge-map cells) of the centre
(``reached``), or the monitor fires: contact with a wall not yet known to be one (``bump`` at the
wall's cell, from the env's ``info["collision"]``: the point env's geometry or MuJoCo contacts), no progress for
``stall_steps`` steps (``stalled``), ``budget`` steps (``timeout``), or the agent can no longer
move (``failed``: the ant flipped over), which ends the goal as failed.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np

from ink.grid import WALL, Cell, GridMap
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
                 budget: int = 200, min_progress: float = 0.02, recenter: float | None = None,
                 unstick_steps: int = 0, seed: int | None = None) -> None:
        self.controller = controller
        self.name = controller.name
        self.radius, self.stall_steps, self.budget, self.min_progress = radius, stall_steps, budget, min_progress
        self.recenter, self.unstick_steps = recenter, unstick_steps
        self.rng = np.random.default_rng(seed)

    def _unstick(self, env: Any, obs: np.ndarray, positions: list, extras: list) -> np.ndarray:
        """After a stall, ``unstick_steps`` uniformly random actions shake the body out of a still
        pose (a learned ant can settle where its own policy holds it); they count as samples."""
        low, high = env.action_space.low, env.action_space.high
        for _ in range(self.unstick_steps):
            obs, *_ = env.step(self.rng.uniform(low, high))
            positions.append(env.position(obs))
            extras.append(env.state_extras(obs))
            if hasattr(env, "flipped") and env.flipped(obs):
                break
        return obs

    def execute(self, env: Any, obs: np.ndarray, subgoal: Cell,
                known: GridMap | None = None) -> tuple[np.ndarray, Execution]:
        """Drive toward ``subgoal``; with the knowledge map ``known``, brushing a wall that is already
        known (the ant's legs along a corridor side) is not news and does not end the execution.

        With ``recenter`` (cells), an agent farther than that from its own cell's centre (after a
        bump or a stall, beside a wall) first walks back to that centre, so that it turns in the
        open instead of against the wall it just touched.
        """
        ab = env.abstraction
        target = ab.center(subgoal)
        radius = self.radius * ab.cell_size
        waypoints = [target]
        here = ab.center(ab.cell_of(env.position(obs)))
        if self.recenter is not None and np.linalg.norm(env.position(obs) - here) > self.recenter * ab.cell_size:
            waypoints.insert(0, here)
        positions, extras, passed = [], [], []
        aim = waypoints.pop(0)
        best = float(np.linalg.norm(env.position(obs) - aim))
        since_progress = 0
        event = MonitorEvent("timeout", subgoal)
        for _ in range(self.budget):
            obs, _, _, _, info = env.step(self.controller.act(env.controller_obs(obs), aim))
            pos = env.position(obs)
            positions.append(pos)
            extras.append(env.state_extras(obs))
            cell = ab.cell_of(pos)
            if not passed or passed[-1] != cell:
                passed.append(cell)
            dist = float(np.linalg.norm(pos - aim))
            if dist <= radius:
                if not waypoints:
                    event = MonitorEvent("reached", subgoal)
                    break
                aim = waypoints.pop(0)
                best, since_progress = float(np.linalg.norm(pos - aim)), 0
                continue
            hit = info.get("collision")
            if hit is not None and (known is None or not known.in_bounds(tuple(hit)) or known[tuple(hit)] != WALL):
                event = MonitorEvent("bump", tuple(hit))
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
                    obs = self._unstick(env, obs, positions, extras)
                    break
        end = ab.cell_of(env.position(obs))
        return obs, Execution(end, [event], positions, len(positions), passed, extras)
