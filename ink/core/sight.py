"""Line of sight on the knowledge grid: which cells a straight move between two cell centres
sweeps, and the farthest cell of a planned path that a straight move reaches through known-free cells.

Cells are unit squares: cell ``(x, y)`` is ``[x, x + 1] x [y, y + 1]``, its centre ``(x + 0.5, y + 0.5)``.
A straight move from the centre of ``a`` to the centre of ``b`` *sweeps* every cell whose square
lies within ``clearance`` cells of the segment (touching counts: with clearance 0, a diagonal
through a grid corner sweeps both cells beside the corner, so it never cuts a corner). A move is
*in sight* when every cell it sweeps is known free.

This is the line-of-sight test of Theta* (Nash, Daniel, Koenig, Felner 2007), used here not inside
the search but as a subgoal rule on the path the 4-connected planner returned
(:mod:`ink.planners.subgoals`), so planning, bumps and D*'s incremental repair are unchanged.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ink.core.grid import FREE, Cell


def segment_square_distance(p: np.ndarray, q: np.ndarray, lo: np.ndarray) -> np.ndarray:
    """The distance from the segment ``p``-``q`` to each unit square with lower corner ``lo[i]``
    (``lo``: ``[n, 2]``); 0 where the segment meets the square."""
    lo = np.asarray(lo, dtype=np.float64).reshape(-1, 2)
    hi = lo + 1.0
    d = q - p
    # the segment meets the square: clip its parameter interval to the slab of each axis (Liang-Barsky)
    t0, t1 = np.zeros(len(lo)), np.ones(len(lo))
    for k in range(2):
        if abs(d[k]) < 1e-12:
            outside = (p[k] < lo[:, k]) | (p[k] > hi[:, k])
            t0 = np.where(outside, 1.0, t0)
            t1 = np.where(outside, 0.0, t1)
        else:
            a, b = (lo[:, k] - p[k]) / d[k], (hi[:, k] - p[k]) / d[k]
            t0, t1 = np.maximum(t0, np.minimum(a, b)), np.minimum(t1, np.maximum(a, b))
    meets = t0 <= t1
    # otherwise the nearest points are an endpoint to the square or a corner to the segment
    def to_square(pt: np.ndarray) -> np.ndarray:
        return np.linalg.norm(np.maximum(np.maximum(lo - pt, pt - hi), 0.0), axis=1)

    best = np.minimum(to_square(p), to_square(q))
    length2 = float(d @ d)
    for corner in (lo, hi, np.stack([lo[:, 0], hi[:, 1]], 1), np.stack([hi[:, 0], lo[:, 1]], 1)):
        t = np.clip(((corner - p) @ d) / length2, 0.0, 1.0) if length2 else np.zeros(len(lo))
        best = np.minimum(best, np.linalg.norm(p + t[:, None] * d - corner, axis=1))
    return np.where(meets, 0.0, best)


def _swept(a: Cell, b: Cell, clearance: float) -> np.ndarray:
    """The cells ``[n, 2]`` (x, y; off any grid too) that a straight move from the centre of ``a``
    to the centre of ``b`` sweeps, in the order the move passes them (by the projection of their
    centres on it)."""
    p, q = np.array(a, dtype=np.float64) + 0.5, np.array(b, dtype=np.float64) + 0.5
    m = int(np.ceil(clearance)) + 1
    ys, xs = np.mgrid[min(a[1], b[1]) - m:max(a[1], b[1]) + m + 1, min(a[0], b[0]) - m:max(a[0], b[0]) + m + 1]
    lo = np.stack([xs.ravel(), ys.ravel()], 1)
    near = lo[segment_square_distance(p, q, lo) <= clearance + 1e-9]
    d = q - p
    along = (near + 0.5 - p) @ d if d @ d else np.zeros(len(near))
    off = np.abs((near + 0.5 - p) @ np.array([-d[1], d[0]]))
    return near[np.lexsort((near[:, 1], near[:, 0], off, np.round(along, 9)))]


def _on_grid(cells: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    h, w = shape
    return (cells[:, 0] >= 0) & (cells[:, 0] < w) & (cells[:, 1] >= 0) & (cells[:, 1] < h)


def swept_cells(a: Cell, b: Cell, clearance: float, shape: tuple[int, int]) -> list[Cell]:
    """The cells ``(x, y)`` of a ``shape`` = (rows, columns) grid that a straight move from the
    centre of ``a`` to the centre of ``b`` sweeps, in the order the move passes them (cells off the
    grid are left out)."""
    swept = _swept(a, b, clearance)
    return [(int(x), int(y)) for x, y in swept[_on_grid(swept, shape)]]


def in_sight(cells: np.ndarray, a: Cell, b: Cell, clearance: float) -> bool:
    """Whether a straight move from ``a`` to ``b`` sweeps only known-free cells of the knowledge
    grid ``cells`` (``[y, x]``), none off the grid (a clearance that reaches past the grid's edge is
    not in sight)."""
    swept = _swept(a, b, clearance)
    return bool(_on_grid(swept, cells.shape).all() and (cells[swept[:, 1], swept[:, 0]] == FREE).all())


def farthest_in_sight(cells: np.ndarray, path: Sequence[Cell], reach: float, clearance: float) -> int:
    """The index in ``path`` (``path[0]``: the agent's cell) of the farthest cell that a straight
    move from ``path[0]`` reaches in sight and within ``reach`` cells (centre to centre); 1 (the
    next cell of the path, as the cell rule) when none beyond it is, or 0 for a one-cell path."""
    if len(path) < 2:
        return 0
    start = path[0]
    for i in range(len(path) - 1, 1, -1):
        c = path[i]
        if np.hypot(c[0] - start[0], c[1] - start[1]) <= reach + 1e-9 and in_sight(cells, start, c, clearance):
            return i
    return 1


__all__ = ["farthest_in_sight", "in_sight", "segment_square_distance", "swept_cells"]
