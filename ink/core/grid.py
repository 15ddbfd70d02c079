"""The knowledge map M: an H x W grid of cells that are unknown, free or a wall.

Conventions used everywhere in InK:

* a cell is ``(x, y)`` with ``x`` the column and ``y`` the row; arrays are indexed ``[y, x]``;
* ``up`` increases ``y`` (the default goal (9, 9) is "up and to the right" of the start (0, 0));
* four actions, unit cost each; a move into a wall (or off the grid) costs 1 and leaves the agent
  in place: that bump is how a wall is learned.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterator

import numpy as np

Cell = tuple[int, int]

UNKNOWN, FREE, WALL = 0, 1, 2
VALUE_NAMES = {UNKNOWN: "unknown", FREE: "free", WALL: "wall"}

#: Action index -> name and (dx, dy). The order is also InK's default tie-breaking order.
ACTIONS: tuple[str, ...] = ("up", "right", "down", "left")
DELTAS: np.ndarray = np.array([(0, 1), (1, 0), (0, -1), (-1, 0)], dtype=np.int64)


def step(cell: Cell, action: int) -> Cell:
    """The unobstructed successor ``cell^action`` (may lie off the grid)."""
    dx, dy = DELTAS[action]
    return (cell[0] + int(dx), cell[1] + int(dy))


def flat_successors(shape: tuple[int, int]) -> list[list[int]]:
    """``succ[c][a]``: the flat index (``y * W + x``) of cell ``c``'s successor under action ``a``,
    or -1 off the grid. The lookup table the search-heavy planners walk on."""
    h, w = shape
    succ = []
    for c in range(h * w):
        x, y = c % w, c // w
        row = []
        for dx, dy in DELTAS:
            nx, ny = x + int(dx), y + int(dy)
            row.append(ny * w + nx if 0 <= nx < w and 0 <= ny < h else -1)
        succ.append(row)
    return succ


def action_between(a: Cell, b: Cell) -> int:
    """The action that moves from ``a`` to the 4-neighbour ``b``."""
    d = (b[0] - a[0], b[1] - a[1])
    for i, (dx, dy) in enumerate(DELTAS):
        if (dx, dy) == d:
            return i
    raise ValueError(f"cells {a} and {b} are not 4-neighbours")


def tie_order(spec: str) -> tuple[int, ...]:
    """Parse a tie-breaking order such as ``"URDL"`` (up, right, down, left) into action indices."""
    letters = {"U": 0, "R": 1, "D": 2, "L": 3}
    order = tuple(letters.get(ch, -1) for ch in spec.upper())
    if sorted(order) != [0, 1, 2, 3]:
        raise ValueError(
            f"tie order {spec!r} must be a permutation of the letters U, R, D, L (e.g. 'URDL')"
        )
    return order


def manhattan(a: Cell, b: Cell) -> int:
    return abs(a[0] - b[0]) + abs(a[1] - b[1])


@dataclass
class GridMap:
    """Knowledge about a grid world: ``cells[y, x]`` is UNKNOWN, FREE or WALL."""

    cells: np.ndarray
    version: int = field(default=0, compare=False)

    @classmethod
    def unknown(cls, shape: tuple[int, int]) -> "GridMap":
        return cls(np.full(shape, UNKNOWN, dtype=np.int8))

    @classmethod
    def from_walls(cls, walls: np.ndarray) -> "GridMap":
        """A fully known map from a boolean wall grid."""
        return cls(np.where(np.asarray(walls, dtype=bool), WALL, FREE).astype(np.int8))

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.cells.shape[0]), int(self.cells.shape[1]))

    @property
    def width(self) -> int:
        return int(self.cells.shape[1])

    @property
    def height(self) -> int:
        return int(self.cells.shape[0])

    def in_bounds(self, cell: Cell) -> bool:
        return 0 <= cell[0] < self.width and 0 <= cell[1] < self.height

    def __getitem__(self, cell: Cell) -> int:
        return int(self.cells[cell[1], cell[0]])

    def set(self, cell: Cell, value: int) -> bool:
        """Record a value; returns whether the map changed. A wall stays a wall."""
        if not self.in_bounds(cell):
            raise ValueError(f"cell {cell} is outside the {self.width}x{self.height} map")
        old = self[cell]
        if old == value:
            return False
        if old == WALL and value == FREE:
            raise ValueError(f"cell {cell} is known to be a wall and cannot become free")
        self.cells[cell[1], cell[0]] = value
        self.version += 1
        return True

    def passable(self, cell: Cell) -> bool:
        """Optimistic assumption: anything not known to be a wall can be entered."""
        return self.in_bounds(cell) and self[cell] != WALL

    def neighbours(self, cell: Cell) -> Iterator[tuple[int, Cell]]:
        """(action, successor) for the in-bounds 4-neighbours of ``cell``."""
        for a in range(4):
            nxt = step(cell, a)
            if self.in_bounds(nxt):
                yield a, nxt

    def walls(self) -> np.ndarray:
        return self.cells == WALL

    def copy(self) -> "GridMap":
        return GridMap(self.cells.copy(), self.version)

    def render(self, marks: dict[Cell, str] | None = None) -> str:
        """ASCII picture, top row first: '#' wall, '.' free, '?' unknown."""
        glyph = {UNKNOWN: "?", FREE: ".", WALL: "#"}
        marks = marks or {}
        rows = []
        for y in range(self.height - 1, -1, -1):
            rows.append("".join(marks.get((x, y), glyph[self[(x, y)]]) for x in range(self.width)))
        return "\n".join(rows)
