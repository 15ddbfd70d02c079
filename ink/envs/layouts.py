"""Maze layouts: one format for every env (a grid of 0/1 cells, 1 = wall, as gymnasium-robotics'
``maze_map``), the shipped layouts, loading from files, and validation with clear messages."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ink.grid import Cell, parse_ascii
from ink.search import UNREACHABLE, distance_field

LAYOUT_DIR = Path(__file__).resolve().parent / "layouts"


class LayoutError(ValueError):
    """A maze layout is malformed or unusable."""


@dataclass(frozen=True)
class Layout:
    """A maze: ``walls[y, x]`` (y up, like every InK grid) and a name."""

    name: str
    walls: np.ndarray

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.walls.shape[0]), int(self.walls.shape[1]))

    def free_cells(self) -> list[Cell]:
        ys, xs = np.nonzero(~self.walls)
        return [(int(x), int(y)) for x, y in zip(xs, ys)]

    def maze_map(self, border: bool = True) -> list[list[int]]:
        """gymnasium-robotics ``maze_map``: rows top first, 1 = wall, with an outer wall by default."""
        rows = self.walls[::-1].astype(int)
        if border:
            rows = np.pad(rows, 1, constant_values=1)
        return rows.tolist()

    def check(self, start: Cell | None = None, goal: Cell | None = None) -> None:
        """Raise :class:`LayoutError` naming the problem: no free cell, start/goal outside or in a
        wall, or the goal unreachable from the start."""
        if not (~self.walls).any():
            raise LayoutError(f"layout {self.name!r} has no free cell")
        h, w = self.shape
        for cell, what in ((start, "start"), (goal, "goal")):
            if cell is None:
                continue
            if not (0 <= cell[0] < w and 0 <= cell[1] < h):
                raise LayoutError(f"layout {self.name!r}: {what} {cell} is outside the {w}x{h} maze")
            if self.walls[cell[1], cell[0]]:
                raise LayoutError(f"layout {self.name!r}: {what} {cell} is in a wall")
        if start is not None and goal is not None:
            if distance_field(self.walls, goal)[start[1], start[0]] >= UNREACHABLE:
                raise LayoutError(f"layout {self.name!r}: the goal {goal} is unreachable from the start {start}")


def parse_layout(text: str, name: str = "custom") -> Layout:
    """Parse a layout: '#'/'1' wall, '.'/'0' free, top row first; lines starting with '#' followed
    by a space are comments. Ragged rows or unknown characters raise :class:`LayoutError`."""
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.startswith("# ")]
    lines = [ln.replace(" ", "") if set(ln) <= set("01 ") else ln for ln in lines]
    try:
        walls = parse_ascii("\n".join(lines))
    except ValueError as exc:
        raise LayoutError(f"layout {name!r}: {exc}") from None
    layout = Layout(name, walls)
    layout.check()
    return layout


def load_layout(name_or_path: str) -> Layout:
    """A shipped layout by name (``u``, ``four_rooms``, ``medium``, ``hard``) or a layout file."""
    shipped = LAYOUT_DIR / f"{name_or_path}.txt"
    path = shipped if shipped.is_file() else Path(name_or_path)
    if not path.is_file():
        raise LayoutError(f"no layout {name_or_path!r}: use one of {shipped_layouts()} or the path of a layout file")
    return parse_layout(path.read_text(), path.stem)


def shipped_layouts() -> list[str]:
    return sorted(p.stem for p in LAYOUT_DIR.glob("*.txt"))
