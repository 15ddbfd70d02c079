"""The ant's recovery behaviour, as a controller around its learned policy.

A learned ant can end a subgoal pressed against the wall it just bumped, or settle in a still pose
its own policy holds. Two remedies, both options of ``lowlevel=ant`` (``conf/lowlevel/ant.yaml``):

- ``recenter``: at the start of an execution, an ant farther than this (cells) from its own
  cell's centre first walks back to that centre, so that it turns in the open;
- ``unstick_after`` / ``unstick_steps`` / ``unstick``: after that many steps without progress
  toward its aim, that many steps shake it loose: the walker's own gait toward a random point half
  a cell off (``wander``, the default), or uniformly random actions within the walker's torque
  (``random``; random full torque threw the weaker stage-5 ant over).

And one learned behaviour: ``righting``, a policy trained to get the ant back on its feet from a
tilt (``python -m ink.train ... train.task=right``), takes over when the torso's up-z falls below
``right_below`` and hands back above ``right_until``; the env then counts the ant as failed only
on its back (``give_up``).

They are ordinary steps of the execution: the monitor sees their contacts, cells and falls. The
generic executor knows nothing of them (:class:`ink.lowlevel.continuous.MonitoredExecutor`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ink.config import AntConf
from ink.envs.abstraction import Abstraction


class Recovery:
    """Wraps a controller (the ant's :class:`ink.lowlevel.policy.PolicyController`)."""

    def __init__(self, inner: Any, abstraction: Abstraction, action_space: Any, conf: AntConf, seed: int,
                 righting: Any = None, up: Any = None) -> None:
        """``conf``: the ``lowlevel=ant`` settings (validated there, defaults in conf/lowlevel/ant.yaml);
        ``righting``: the learned recovery's controller (``conf.righting`` loaded), with ``up(obs)``."""
        self.inner, self.ab = inner, abstraction
        self.name = f"{inner.name}+recovery"
        # random actions within the walker's own torque (a checkpoint trained with train.action_scale):
        # full-torque shakes throw a weakened ant over
        scale = float(getattr(inner, "action_scale", 1.0))
        self.low, self.high = scale * action_space.low, scale * action_space.high
        self.radius, self.recenter = conf.radius * abstraction.cell_size, conf.recenter
        self.unstick_after, self.unstick_steps = conf.unstick_after, conf.unstick_steps
        self.unstick, self.wander_aim = conf.unstick, np.zeros(2)
        self.min_progress = conf.min_progress * abstraction.cell_size
        self.rng = np.random.default_rng(seed)
        self.aims: list[np.ndarray] = []
        self.best, self.since, self.shaking = np.inf, 0, 0
        if righting is not None and up is None:
            raise ValueError("righting needs the env's up(obs), the z of the torso's up axis")
        self.righting, self.up, self.right_below, self.right_until = righting, up, conf.right_below, conf.right_until
        self.uprighting = False  # the righting policy has the ant now
        self.rightings = 0  # times it took over (whether or not the ant then got up)

    def start(self, obs: np.ndarray, target: np.ndarray) -> None:
        pos = np.asarray(obs[:2], dtype=np.float64)
        here = self.ab.center(self.ab.cell_of(pos))
        off = self.recenter is not None and np.linalg.norm(pos - here) > self.recenter * self.ab.cell_size
        self.aims = [here, target] if off else [target]
        self.best, self.since, self.shaking = np.inf, 0, 0
        self.inner.start(obs, self.aims[0])

    def act(self, obs: np.ndarray, target: np.ndarray) -> np.ndarray:
        if self.righting is not None:
            up = self.up(obs)
            if not self.uprighting and up < self.right_below:
                self.uprighting, self.rightings = True, self.rightings + 1
            elif self.uprighting and up > self.right_until:
                self.uprighting = False
                self.best, self.since = np.inf, 0  # walking again: progress counts from here
            if self.uprighting:
                return self.righting.act(obs, np.asarray(obs[:2], dtype=np.float64))
        if self.shaking:
            self.shaking -= 1
            return self._shake(obs)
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
                if self.unstick == "wander":  # half a cell off in a random direction (random draws nothing here)
                    angle = self.rng.uniform(0.0, 2 * np.pi)
                    self.wander_aim = pos + 0.5 * self.ab.cell_size * np.array([np.cos(angle), np.sin(angle)])
                return self._shake(obs)
        return self.inner.act(obs, aim)

    def _shake(self, obs: np.ndarray) -> np.ndarray:
        """One step of unsticking: a uniformly random action, or the walker's own gait toward a
        random point half a cell away (``wander``: no torque it was not trained to produce)."""
        if self.unstick == "wander":
            return self.inner.act(obs, self.wander_aim)
        return self.rng.uniform(self.low, self.high)
