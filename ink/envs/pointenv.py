"""The paper's noisy point environment (as in SoRB), pure numpy.

State: the 2D position (maze units times ``resize``). Action: a position increment in [-1, 1]^2,
plus Gaussian noise (std ``noise``), clipped to [-1, 1]^2. Motion is integrated in ``substeps``
small steps, each refused if it would enter a wall cell or leave the maze, so the point never
passes through a wall; ``info["collision"]`` reports the wall cell it pushed into.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from ink.core.grid import Cell
from ink.envs.abstraction import Abstraction
from ink.envs.layouts import Layout


class PointEnv(gym.Env):
    metadata = {"render_modes": []}

    def __init__(self, layout: Layout, resize: int, noise: float, substeps: int,
                 resolution: int = 1, start: Cell | None = None, goal: Cell | None = None,
                 goal_radius: float = 0.5) -> None:
        """``resize``, ``noise``, ``substeps``: ``env=pointenv``'s settings (conf/env/pointenv.yaml);
        ``goal_radius``: this gymnasium env's own episode end, which InK's loop does not use (its
        executor's is ``lowlevel.radius``)."""
        self.layout = layout
        self.walls = layout.walls
        self.resize, self.noise, self.substeps = int(resize), float(noise), int(substeps)
        self.abstraction = Abstraction(layout.shape, float(resize), (0.0, 0.0), int(resolution))
        self.grid_shape = self.abstraction.grid_shape
        h, w = layout.shape
        self.size = np.array([w * self.resize, h * self.resize], dtype=np.float64)
        self.observation_space = gym.spaces.Box(0.0, float(self.size.max()), shape=(2,), dtype=np.float64)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        free = layout.free_cells()
        self.start = start if start is not None else free[0]
        self.goal = goal if goal is not None else free[-1]
        self.goal_radius = goal_radius
        self.pos = np.zeros(2)
        self._wx, self._wy = float(self.size[0]), float(self.size[1])
        self._wall_rows = self.walls.tolist()
        self._noise_buf: list[list[float]] = []
        self._noise_i = 0
        self._goal_pos = (0.0, 0.0)
        self._cell_size = self.abstraction.cell_size
        self._gh, self._gw = self.grid_shape

    # -- geometry ------------------------------------------------------------------------------
    def cell_of(self, pos: np.ndarray) -> Cell:
        return self.abstraction.cell_of(pos)

    def maze_cell(self, pos: np.ndarray) -> Cell:
        return (int(pos[0] // self.resize), int(pos[1] // self.resize))

    def blocked(self, x: float, y: float) -> bool:
        """Whether the point (x, y) lies in a wall cell or outside the maze (pure Python: hot path)."""
        if x < 0.0 or y < 0.0 or x >= self._wx or y >= self._wy:
            return True
        return self._wall_rows[int(y // self.resize)][int(x // self.resize)]

    # -- what the InK loop reads from any continuous env
    def position(self, obs: np.ndarray) -> np.ndarray:
        return np.asarray(obs[:2], dtype=np.float64)

    def controller_obs(self, obs: np.ndarray) -> np.ndarray:
        return obs

    def state_extras(self, obs: np.ndarray) -> dict:
        return {}

    def velocity(self, obs: np.ndarray) -> np.ndarray:
        return np.zeros(2)  # a velocity-controlled point: the action is the displacement

    def failed(self, obs: np.ndarray) -> bool:
        return False  # the point can always move on

    # -- gymnasium API ---------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = options or {}
        self.start = tuple(options.get("start", self.start))
        self.goal = tuple(options.get("goal", self.goal))
        self.layout.check(self._maze(self.start), self._maze(self.goal))
        self.pos = self.abstraction.center(self.start)
        self._goal_pos = tuple(self.abstraction.center(self.goal))
        self._noise_buf, self._noise_i = [], 0
        return self.pos.copy(), {"cell": self.cell_of(self.pos)}

    def _maze(self, cell: Cell) -> Cell:
        r = self.abstraction.resolution
        return (cell[0] // r, cell[1] // r)

    def _noise(self) -> tuple[float, float]:
        if self._noise_i >= len(self._noise_buf):
            self._noise_buf = self.np_random.normal(0.0, self.noise, size=(4096, 2)).tolist()
            self._noise_i = 0
        n = self._noise_buf[self._noise_i]
        self._noise_i += 1
        return n[0], n[1]

    def step(self, action: np.ndarray):
        ax, ay = float(action[0]), float(action[1])
        if self.noise > 0:
            nx, ny = self._noise()
            ax, ay = ax + nx, ay + ny
        ax, ay = min(max(ax, -1.0), 1.0), min(max(ay, -1.0), 1.0)
        dx, dy = ax / self.substeps, ay / self.substeps
        x, y = float(self.pos[0]), float(self.pos[1])
        collision: Cell | None = None
        blocked = self.blocked
        r = self.resize
        ex, ey = x + ax, y + ay
        if (0.0 <= ex < self._wx and 0.0 <= ey < self._wy and ex // r == x // r and ey // r == y // r):
            return self._finish(ex, ey, None)  # the step stays inside one free cell: no wall to meet
        for _ in range(self.substeps):
            if not blocked(x + dx, y + dy):
                x, y = x + dx, y + dy
                continue
            if collision is None:  # the cell pushed into; off the maze it lies outside the map
                size = self.abstraction.cell_size
                collision = (math.floor((x + dx) / size), math.floor((y + dy) / size))
            # slide along whichever axis is still free
            if dx and not blocked(x + dx, y):
                x += dx
            elif dy and not blocked(x, y + dy):
                y += dy
        return self._finish(x, y, collision)

    def _finish(self, x: float, y: float, collision: Cell | None):
        self.pos = obs = np.array((x, y))
        gx, gy = self._goal_pos
        terminated = (x - gx) ** 2 + (y - gy) ** 2 <= self.goal_radius ** 2
        size = self._cell_size
        cell = (min(int(x // size), self._gw - 1), min(int(y // size), self._gh - 1))
        return obs.copy(), float(terminated), terminated, False, {"cell": cell, "collision": collision}
