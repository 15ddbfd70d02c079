"""The ant's recovery behaviour, as a controller around its learned policy.

A learned ant can end a subgoal pressed against the wall it just bumped, or settle in a still pose
its own policy holds. Two remedies, both options of ``lowlevel=ant`` (``conf/lowlevel/ant.yaml``):

- ``recenter``: at the start of an execution, an ant farther than this (cells) from its own
  cell's centre first walks back to that centre, so that it turns in the open;
- ``unstick_after`` / ``unstick_steps``: after that many steps without progress toward its aim,
  that many uniformly random actions shake it loose.

They are ordinary steps of the execution: the monitor sees their contacts, cells and falls. The
generic executor knows nothing of them (:class:`ink.lowlevel.continuous.MonitoredExecutor`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ink.envs.abstraction import Abstraction


class Recovery:
    """Wraps a controller (the ant's :class:`ink.lowlevel.policy.PolicyController`)."""

    def __init__(self, inner: Any, abstraction: Abstraction, action_space: Any, radius: float,
                 recenter: float | None, unstick_after: int, unstick_steps: int, seed: int,
                 min_progress: float = 0.02) -> None:
        self.inner, self.ab = inner, abstraction
        self.name = f"{inner.name}+recovery"
        self.low, self.high = action_space.low, action_space.high
        self.radius, self.recenter = radius * abstraction.cell_size, recenter
        self.unstick_after, self.unstick_steps = unstick_after, unstick_steps
        self.min_progress = min_progress * abstraction.cell_size
        self.rng = np.random.default_rng(seed)
        self.aims: list[np.ndarray] = []
        self.best, self.since, self.shaking = np.inf, 0, 0

    def start(self, obs: np.ndarray, target: np.ndarray) -> None:
        pos = np.asarray(obs[:2], dtype=np.float64)
        here = self.ab.center(self.ab.cell_of(pos))
        off = self.recenter is not None and np.linalg.norm(pos - here) > self.recenter * self.ab.cell_size
        self.aims = [here, target] if off else [target]
        self.best, self.since, self.shaking = np.inf, 0, 0
        self.inner.start(obs, self.aims[0])

    def act(self, obs: np.ndarray, target: np.ndarray) -> np.ndarray:
        if self.shaking:
            self.shaking -= 1
            return self.rng.uniform(self.low, self.high)
        pos = np.asarray(obs[:2], dtype=np.float64)
        if len(self.aims) > 1 and np.linalg.norm(pos - self.aims[0]) <= self.radius:
            self.aims.pop(0)  # back at the centre: now the subgoal
            self.best, self.since = np.inf, 0
        aim = self.aims[0] if self.aims else target
        dist = float(np.linalg.norm(pos - aim))
        if dist < self.best - self.min_progress:
            self.best, self.since = dist, 0
        else:
            self.since += 1
            if self.unstick_steps and self.since >= self.unstick_after:
                self.since, self.shaking = 0, self.unstick_steps - 1
                return self.rng.uniform(self.low, self.high)
        return self.inner.act(obs, aim)
