"""Environments: the symbolic grid and the continuous mazes (the noisy point env, PointMaze and
AntMaze), all with the gymnasium API, and the protocols that the InK loop, the executor and the
factory use of them (declared here; ``tests/test_layouts_envs.py`` checks every env against them)."""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from ink.core.grid import Cell


@runtime_checkable
class CellEnv(Protocol):
    """What the InK loop (``ink.loop.agent``) and the grid's one-step low level use: gymnasium's
    ``reset`` / ``step`` (``info["collision"]``: the knowledge cell of a wall touched, or None), the
    knowledge grid's shape and the cell an observation is in."""

    grid_shape: tuple[int, int]

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]: ...

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict]: ...

    def cell_of(self, obs: np.ndarray) -> Cell: ...


@runtime_checkable
class MazeEnv(CellEnv, Protocol):
    """A continuous maze, as the monitored executor, the controllers, the factory and the trace's
    ``/world`` record use it: its layout, the position <-> cell abstraction, the action space, and
    what a controller reads of an observation; ``failed``: the body cannot go on (the ant flipped)."""

    layout: Any  # ink.envs.layouts.Layout
    abstraction: Any  # ink.envs.abstraction.Abstraction
    action_space: Any

    def position(self, obs: np.ndarray) -> np.ndarray: ...

    def controller_obs(self, obs: np.ndarray) -> np.ndarray: ...

    def state_extras(self, obs: np.ndarray) -> dict: ...

    def velocity(self, obs: np.ndarray) -> np.ndarray: ...

    def failed(self, obs: np.ndarray) -> bool: ...


def judges_its_goal(env: Any) -> bool:
    """The env has a goal point and a success test of its own (OGBench's: ``goal_point()`` and
    ``info["goal_success"]`` within its ``goal_tol``): its goal's last leg drives to that point, and
    the goal is reached only when its step says so, not on entering the goal cell."""
    return hasattr(env, "goal_point")


__all__ = ["CellEnv", "MazeEnv", "judges_its_goal"]
