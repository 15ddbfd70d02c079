"""The one mapping between continuous positions and symbolic cells.

A maze cell ``(x, y)`` covers ``[x, x+1) x [y, y+1)`` in maze units; ``scale`` maze-world units per
maze cell and ``origin`` (the world position of the maze's lower-left corner) place it in an env;
``resolution`` knowledge-map vertices per maze cell refine it (1 by default).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ink.core.grid import Cell


@dataclass(frozen=True)
class Abstraction:
    maze_shape: tuple[int, int]  # (rows, columns) of the maze
    scale: float = 1.0  # world units per maze cell
    origin: tuple[float, float] = (0.0, 0.0)  # world position of the maze's lower-left corner
    resolution: int = 1  # knowledge-map cells per maze cell, per axis

    def __post_init__(self) -> None:
        if self.resolution < 1 or self.scale <= 0:
            raise ValueError(f"resolution must be >= 1 and scale > 0, got {self.resolution}, {self.scale}")

    @property
    def grid_shape(self) -> tuple[int, int]:
        return (self.maze_shape[0] * self.resolution, self.maze_shape[1] * self.resolution)

    @property
    def cell_size(self) -> float:
        return self.scale / self.resolution

    def cell_of(self, pos: np.ndarray) -> Cell:
        """The knowledge-map cell containing a world position (clamped to the map)."""
        h, w = self.grid_shape
        size = self.cell_size
        x = math.floor((float(pos[0]) - self.origin[0]) / size)
        y = math.floor((float(pos[1]) - self.origin[1]) / size)
        return (min(max(x, 0), w - 1), min(max(y, 0), h - 1))

    def center(self, cell: Cell) -> np.ndarray:
        """World position of a knowledge-map cell's centre."""
        return self.point((cell[0] + 0.5, cell[1] + 0.5))

    def point(self, p: tuple[float, float]) -> np.ndarray:
        """World position of a point in knowledge-map cell units (cell ``(x, y)`` spans ``[x, x+1] x [y, y+1]``)."""
        return np.array([self.origin[0] + p[0] * self.cell_size, self.origin[1] + p[1] * self.cell_size])

    def refine(self, walls: np.ndarray) -> np.ndarray:
        """Maze walls at the knowledge map's resolution."""
        r = self.resolution
        return np.repeat(np.repeat(walls, r, axis=0), r, axis=1)
