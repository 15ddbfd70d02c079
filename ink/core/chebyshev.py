"""Chebyshev (L-infinity) geodesics among walls on a lattice: the length of the shortest path
that stays out of the wall cells when a straight and a diagonal move cost the same.

A lattice of ``per_unit`` points a unit is laid over a grid of wall cells ``resize`` units wide
(cell centres and wall edges are lattice points). Moves are 8-connected, of Chebyshev length
``1 / per_unit``, breadth first from the goal. A move may run along a wall's face but not through
it: a diagonal crosses one lattice square, which must be free; a straight move runs along an edge,
one of whose two squares must be free; and no move ends on a point where two wall cells meet only
at their corners (a point cannot slip between them). Because the walls' edges lie on the lattice,
the lengths do not change with a finer lattice.

Two users: the point env's physical floor (:mod:`ink.envs.floor`, on the true maze in world
units) and the ``geodesic`` subgoal rule (:func:`ink.core.sight.farthest_on_geodesic`, on the
knowledge map in cell units, unknown cells passable).
"""

from __future__ import annotations

import math

import numpy as np

from ink.core.search import UNREACHABLE

# the 8 moves (dx, dy) on the lattice, in lattice points
MOVES = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)]


def _shifted(dx: int, dy: int, shape: tuple[int, int]) -> tuple[tuple[slice, slice], tuple[slice, slice]]:
    """Index pairs ``(here, there)`` of a ``shape`` array such that ``there`` is ``here`` moved by
    ``(dx, dy)`` (x along columns), both cut to the array."""
    h, w = shape
    here = (slice(max(0, -dy), h - max(0, dy)), slice(max(0, -dx), w - max(0, dx)))
    there = (slice(max(0, dy), h - max(0, -dy)), slice(max(0, dx), w - max(0, -dx)))
    return here, there


def lattice_squares(walls: np.ndarray, resize: int, per_unit: int) -> np.ndarray:
    """Free lattice squares ``bool[rows, cols]`` of a maze ``walls[y, x]`` at ``resize`` world
    units a cell and ``per_unit`` lattice points a world unit, padded by one wall square all round."""
    k = int(resize) * int(per_unit)
    free = ~np.repeat(np.repeat(np.asarray(walls, dtype=bool), k, axis=0), k, axis=1)
    return np.pad(free, 1, constant_values=False)


def allowed_moves(free: np.ndarray) -> dict[tuple[int, int], np.ndarray]:
    """For each move ``(dx, dy)``, ``bool[points]`` of the lattice points ``(i, j)`` (``points`` =
    the unpadded lattice, one more than the squares per axis) from which it is allowed, given the
    padded free squares of :func:`lattice_squares` (square ``(u, v)`` of the unpadded maze is
    ``free[v + 1, u + 1]``; point ``(i, j)`` is the lower-left corner of square ``(i, j)``)."""
    # the four squares around point (i, j): below-left (i-1, j-1), below-right (i, j-1), above-left, above-right
    bl, br, al, ar = free[:-1, :-1], free[:-1, 1:], free[1:, :-1], free[1:, 1:]
    pinch = (bl & ar & ~br & ~al) | (br & al & ~bl & ~ar)  # two walls meeting only at their corners
    ok = (bl | br | al | ar) & ~pinch  # a point the point may stand on
    out = {}
    for dx, dy in MOVES:
        dest = np.zeros_like(ok)  # the move's end point is on the lattice and may be stood on
        here, there = _shifted(dx, dy, ok.shape)
        dest[here] = ok[there]
        if dx and dy:  # crosses the square between the two points
            crossed = {(1, 1): ar, (1, -1): br, (-1, 1): al, (-1, -1): bl}[(dx, dy)]
        elif dx:  # runs along a horizontal edge: the square above or below it on that side
            crossed = (ar | br) if dx > 0 else (al | bl)
        else:
            crossed = (al | ar) if dy > 0 else (bl | br)
        out[(dx, dy)] = ok & dest & crossed
    return out


def chebyshev_field(walls: np.ndarray, resize: int, goal: tuple[float, float], per_unit: int = 2) -> np.ndarray:
    """The Chebyshev geodesic distance (world units) from every lattice point ``[j, i]`` (world
    position ``(i, j) / per_unit``) to the world position ``goal`` (a lattice point), through the
    maze's free space; ``inf`` where it cannot be reached."""
    free = lattice_squares(walls, resize, per_unit)
    moves = allowed_moves(free)
    h, w = free.shape[0] - 1, free.shape[1] - 1
    gi, gj = (int(round(c * per_unit)) for c in goal)
    if not (math.isclose(gi, goal[0] * per_unit) and math.isclose(gj, goal[1] * per_unit)):
        raise ValueError(f"goal {goal} is not a lattice point at {per_unit} points a world unit")
    dist = np.full((h, w), UNREACHABLE, dtype=np.int64)
    frontier = np.zeros((h, w), dtype=bool)
    frontier[gj, gi] = True
    seen = frontier.copy()
    level = 0
    while frontier.any():
        dist[frontier] = level
        grown = np.zeros_like(frontier)
        for (dx, dy), ok in moves.items():  # a point whose move (dx, dy) lands on the frontier joins it
            here, there = _shifted(dx, dy, (h, w))
            grown[here] |= ok[here] & frontier[there]
        frontier = grown & ~seen
        seen |= frontier
        level += 1
    return np.where(dist < UNREACHABLE, dist / per_unit, np.inf)


def chebyshev_length(walls: np.ndarray, resize: int, start: tuple[float, float], goal: tuple[float, float],
                     per_unit: int = 2) -> float:
    """The Chebyshev geodesic length (world units) between two world positions that are lattice
    points (cell centres are, at 2 units a cell)."""
    field = chebyshev_field(walls, resize, goal, per_unit)
    return float(field[int(round(start[1] * per_unit)), int(round(start[0] * per_unit))])


__all__ = ["allowed_moves", "chebyshev_field", "chebyshev_length", "lattice_squares"]
