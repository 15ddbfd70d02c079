"""The symbolic grid environment: a known true world, bump sensing, one cell per step."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from ink.core.grid import Cell, step


class GridEnv(gym.Env):
    """A 4-connected grid world with walls ``walls[y, x]``.

    Observation: the agent's cell ``[x, y]``. Actions: 0 up, 1 right, 2 down, 3 left. A move into a
    wall or off the grid costs its step and leaves the agent in place (``info["bumped"]``).
    Reward -1 per step; ``terminated`` when the goal cell is reached.
    """

    metadata = {"render_modes": []}

    def __init__(self, walls: np.ndarray, start: Cell = (0, 0), goal: Cell = (9, 9)) -> None:
        self.walls = np.asarray(walls, dtype=bool)
        if self.walls.ndim != 2 or not self.walls.size:
            raise ValueError(f"grid walls must be a non-empty 2D array, got shape {self.walls.shape}")
        self.grid_shape: tuple[int, int] = (int(self.walls.shape[0]), int(self.walls.shape[1]))
        h, w = self.grid_shape
        self.observation_space = gym.spaces.Box(0, max(h, w) - 1, shape=(2,), dtype=np.int64)
        self.action_space = gym.spaces.Discrete(4)
        self.start, self.goal = self._check(start, "start"), self._check(goal, "goal")
        self.cell = self.start

    def _check(self, cell: Cell, what: str) -> Cell:
        cell = (int(cell[0]), int(cell[1]))
        h, w = self.grid_shape
        if not (0 <= cell[0] < w and 0 <= cell[1] < h):
            raise ValueError(f"{what} {cell} is outside the {w}x{h} grid")
        if self.walls[cell[1], cell[0]]:
            raise ValueError(f"{what} {cell} is a wall cell in this world")
        return cell

    def cell_of(self, obs: np.ndarray) -> Cell:
        return (int(obs[0]), int(obs[1]))

    def _obs(self) -> np.ndarray:
        return np.array(self.cell, dtype=np.int64)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = options or {}
        if "start" in options:
            self.start = self._check(options["start"], "start")
        if "goal" in options:
            self.goal = self._check(options["goal"], "goal")
        self.cell = self.start
        return self._obs(), {"cell": self.cell}

    def step(self, action: int):
        nxt = step(self.cell, int(action))
        h, w = self.grid_shape
        bumped = not (0 <= nxt[0] < w and 0 <= nxt[1] < h) or bool(self.walls[nxt[1], nxt[0]])
        if not bumped:
            self.cell = nxt
        terminated = self.cell == self.goal
        return self._obs(), -1.0, terminated, False, {"bumped": bumped, "target": nxt, "cell": self.cell}
