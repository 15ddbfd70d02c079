"""The ant's recovery from a fall: a righting policy that gets it back on its feet.

When the torso's up axis tips below ``below`` (0.5: about 60 degrees from upright; walking the ant
never tips past 0.56 in the 312 runs that reach their goal on the large mazes), the monitor
(:class:`ink.lowlevel.continuous.MonitoredExecutor`) records a ``fell`` event and hands the body to
the righting policy; when the ant stands again (up-z >= 0.8, torso >= 0.4 high, ``hold`` steps in
a row) it records ``righted`` and the walker goes on toward its subgoal from where the body is. The
execution fails only when the ant has not stood up after ``limit`` steps of righting.

The policy is a PPO actor trained with ``python -m ink.train env=antmaze train.task=right``
(:class:`ink.lowlevel.arenas.RightingArena`, from the tipping states of :mod:`ink.lowlevel.tipping`);
it sees what the walker sees, with its own position as the target. Its options are ``lowlevel=ant``'s
``righting`` / ``right_below`` / ``right_for`` (``conf/lowlevel/ant.yaml``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ink.lowlevel.arenas import STAND_HEIGHT, UPRIGHT
from ink.lowlevel.policy import PolicyController


class Righting:
    """A :class:`ink.lowlevel.continuous.Recovery`: the ant's learned righting."""

    def __init__(self, checkpoint: str, up_z: Any, below: float, limit: int, seed: int, stochastic: bool = True) -> None:
        """``up_z(obs)``: the env's (the z of the torso's up axis); ``seed``: the policy's noise."""
        self.policy = PolicyController(checkpoint, stochastic=stochastic, seed=seed)
        train = self.policy.meta.get("train", {})
        if train.get("task") != "right":
            raise ValueError(f"{self.policy.path} was not trained to right the ant (train.task=right)")
        self.path = self.policy.path
        self.up_z, self.below, self.limit = up_z, float(below), int(limit)
        self.hold = int(train.get("right_hold", 20))

    def tipped(self, obs: np.ndarray) -> bool:
        """The body has tipped past the hand-over point."""
        return self.up_z(obs) < self.below

    def standing(self, obs: np.ndarray) -> bool:
        """One step of standing (``hold`` in a row count as righted)."""
        return bool(self.up_z(obs) >= UPRIGHT and obs[2] >= STAND_HEIGHT)

    def start(self, obs: np.ndarray) -> None:
        self.policy.start(obs, np.asarray(obs[:2], dtype=np.float64))

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.policy.act(obs, np.asarray(obs[:2], dtype=np.float64))
