"""The shipped ant's controller: its learned policy, unstuck by its own gait when it stops making progress.

A learned ant can end a subgoal pressed against the wall it just bumped, or settle in a still pose
its own policy holds. After ``unstick_after`` steps that bring it no nearer its aim than its best by
``min_progress`` cells, ``unstick_steps`` steps of the walker's own gait toward a random point half a
cell off shake it loose (no torque it was not trained to produce). These steps are ordinary steps of
the execution: the monitor sees their contacts, cells and falls, and the generic executor knows
nothing of them (:class:`ink.lowlevel.continuous.MonitoredExecutor`). Its options are
``lowlevel=ant``'s (``conf/lowlevel/ant.yaml``).

Where the ant lives: its body is :class:`ink.envs.mujoco.AntMaze` (one class of the maze env), its
controller is here, its training arenas are :mod:`ink.lowlevel.arenas` and its recipe (the six
stages that made ``antmaze.pt``) is in ``python -m ink.train``'s docstring and docs/lowlevel.md.
Its recovery from a fall (``lowlevel.righting``, :mod:`ink.lowlevel.righting`) is its ``recovery``
attribute, which the monitor hands the body when it tips. The experiments that changed no shipped
outcome (recentring, random unsticking, tilt and smoothness costs, cell goals, a critic warm-up)
left the code in December 2026; docs/lowlevel.md keeps one line on each and git history their code.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ink.config import AntConf
from ink.envs.abstraction import Abstraction


class AntController:
    """Wraps the ant's :class:`ink.lowlevel.policy.PolicyController` with its unsticking."""

    def __init__(self, inner: Any, abstraction: Abstraction, conf: AntConf, seed: int) -> None:
        """``conf``: the ``lowlevel=ant`` settings (validated there, defaults in conf/lowlevel/ant.yaml);
        ``seed``: the wander points' (:attr:`ink.build.Seeds.recovery`)."""
        self.inner, self.ab = inner, abstraction
        self.name = f"{inner.name}+recovery"
        self.trained_reach = inner.trained_reach
        self.unstick_after, self.unstick_steps = conf.unstick_after, conf.unstick_steps
        self.min_progress = conf.min_progress * abstraction.cell_size
        self.rng = np.random.default_rng(seed)
        self.wander_aim = np.zeros(2)
        self.best, self.since, self.shaking = np.inf, 0, 0
        self.recovery: Any = None  # the righting policy (lowlevel.righting), handed the body by the monitor

    def start(self, obs: np.ndarray, target: np.ndarray) -> None:
        self.best, self.since, self.shaking = np.inf, 0, 0
        self.inner.start(obs, target)

    def act(self, obs: np.ndarray, target: np.ndarray) -> np.ndarray:
        if self.shaking:
            self.shaking -= 1
            return self.inner.act(obs, self.wander_aim)
        pos = np.asarray(obs[:2], dtype=np.float64)
        dist = float(np.linalg.norm(pos - target))
        if dist < self.best - self.min_progress:
            self.best, self.since = dist, 0
        else:
            self.since += 1
            if self.unstick_steps and self.since >= self.unstick_after:
                self.since, self.shaking = 0, self.unstick_steps - 1
                angle = self.rng.uniform(0.0, 2 * np.pi)  # half a cell off in a random direction
                self.wander_aim = pos + 0.5 * self.ab.cell_size * np.array([np.cos(angle), np.sin(angle)])
                return self.inner.act(obs, self.wander_aim)
        return self.inner.act(obs, target)
