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

import functools
from typing import Sequence

import numpy as np

from ink.core.chebyshev import chebyshev_field
from ink.core.grid import FREE, WALL, Cell
from ink.core.search import distance_field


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


def _swept_between(p: np.ndarray, q: np.ndarray, clearance: float) -> np.ndarray:
    """The cells ``[n, 2]`` (x, y; off any grid too) that a straight move between the points ``p``
    and ``q`` (cell units: the centre of cell ``(x, y)`` is ``(x + 0.5, y + 0.5)``) sweeps, in the
    order the move passes them (by the projection of their centres on it)."""
    m = int(np.ceil(clearance)) + 1
    lo_x, hi_x = int(np.floor(min(p[0], q[0]))), int(np.floor(max(p[0], q[0])))
    lo_y, hi_y = int(np.floor(min(p[1], q[1]))), int(np.floor(max(p[1], q[1])))
    ys, xs = np.mgrid[lo_y - m:hi_y + m + 1, lo_x - m:hi_x + m + 1]
    lo = np.stack([xs.ravel(), ys.ravel()], 1)
    near = lo[segment_square_distance(p, q, lo) <= clearance + 1e-9]
    d = q - p
    along = (near + 0.5 - p) @ d if d @ d else np.zeros(len(near))
    off = np.abs((near + 0.5 - p) @ np.array([-d[1], d[0]]))
    return near[np.lexsort((near[:, 1], near[:, 0], off, np.round(along, 9)))]


def _on_grid(cells: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    h, w = shape
    return (cells[:, 0] >= 0) & (cells[:, 0] < w) & (cells[:, 1] >= 0) & (cells[:, 1] < h)


def _centre(cell: Cell) -> np.ndarray:
    return np.array(cell, dtype=np.float64) + 0.5


def swept_cells(a: Cell, b: Cell, clearance: float, shape: tuple[int, int]) -> list[Cell]:
    """The cells ``(x, y)`` of a ``shape`` = (rows, columns) grid that a straight move from the
    centre of ``a`` to the centre of ``b`` sweeps, in the order the move passes them (cells off the
    grid are left out)."""
    return swept_between(a, _centre(b), shape, clearance)


def in_sight(cells: np.ndarray, a: Cell, b: Cell, clearance: float) -> bool:
    """Whether a straight move from ``a`` to ``b`` sweeps only known-free cells of the knowledge
    grid ``cells`` (``[y, x]``), none off the grid (a clearance that reaches past the grid's edge is
    not in sight)."""
    return point_in_sight(cells, a, _centre(b), clearance)


def swept_between(a: Cell, q: np.ndarray, shape: tuple[int, int], clearance: float = 0.0) -> list[Cell]:
    """:func:`swept_cells` from the centre of ``a`` to the point ``q`` (cell units)."""
    swept = _swept_between(_centre(a), np.asarray(q, dtype=np.float64), clearance)
    return [(int(x), int(y)) for x, y in swept[_on_grid(swept, shape)]]


def point_in_sight(cells: np.ndarray, a: Cell, q: np.ndarray, clearance: float) -> bool:
    """:func:`in_sight` from the centre of ``a`` to the point ``q`` (cell units)."""
    swept = _swept_between(_centre(a), np.asarray(q, dtype=np.float64), clearance)
    return bool(_on_grid(swept, cells.shape).all() and (cells[swept[:, 1], swept[:, 0]] == FREE).all())


def _farthest_on_leg(cells: np.ndarray, start: Cell, a: Cell, b: Cell, reach: float, clearance: float,
                     steps: int) -> tuple[float, np.ndarray] | None:
    """The largest fraction ``k / steps`` of the leg from the centre of ``a`` to that of ``b`` (not
    its middle, on the two cells' shared edge, where which cell the point is in is a matter of
    rounding) whose point a straight move from the centre of ``start`` reaches in sight and within
    ``reach``, with the point; None when no fraction is."""
    p, q, origin = _centre(a), _centre(b), _centre(start)
    for k in range(steps - 1, 0, -1):
        if 2 * k == steps:
            continue
        point = p + (k / steps) * (q - p)
        if np.linalg.norm(point - origin) <= reach + 1e-9 and point_in_sight(cells, start, point, clearance):
            return k / steps, point
    return None


def farthest_point_in_sight(cells: np.ndarray, path: Sequence[Cell], reach: float, clearance: float,
                            steps: int = 8) -> tuple[int, np.ndarray | None]:
    """The farthest point of the path's polyline (centre to centre) that a straight move from the
    centre of ``path[0]`` reaches in sight and within ``reach``: the cell index of
    :func:`farthest_in_sight`, and a point (cell units) on the polyline's next leg beyond that
    cell, at the largest of ``1 / steps, 2 / steps, ...`` of the leg (short of its middle's cell
    edge) that is in sight and in reach; ``None`` when no point beyond the cell is (or the cell is
    the path's end). The point lies in the cell ``cell_at(path, i, point)`` names."""
    i = farthest_in_sight(cells, path, reach, clearance)
    if i == 0 or i >= len(path) - 1:
        return i, None
    found = _farthest_on_leg(cells, path[0], path[i], path[i + 1], reach, clearance, steps)
    return i, None if found is None else found[1]


def farthest_on_shortest(cells: np.ndarray, path: Sequence[Cell], reach: float, clearance: float,
                         steps: int = 8) -> tuple[Cell, np.ndarray | None] | None:
    """Like :func:`farthest_point_in_sight`, over every shortest path rather than the one planned.

    ``path`` runs from the agent's cell to the goal on the knowledge grid ``cells`` with unknown
    cells passable (as D* Lite and A* plan). When it is a shortest such path, the cells on *some*
    shortest path are those whose distances from both ends add up to its length; of those known
    free, in sight and within ``reach``, the one nearest the goal (the farthest along) is the
    subgoal, and then, as the polyline rule does, the farthest point in sight of a leg from it to a
    next cell on a shortest path. Returns ``(cell, point or None)``, or ``None`` when ``path`` is
    not a shortest path (a planner probing for walls, BWTS) or no cell beyond the next is in sight."""
    start, goal = tuple(path[0]), tuple(path[-1])
    walls = cells == WALL
    from_start, to_goal = distance_field(walls, start), distance_field(walls, goal)
    n = int(to_goal[start[1], start[0]])
    if n != len(path) - 1 or n < 2:
        return None
    on = (from_start + to_goal == n) & (cells == FREE)
    ys, xs = np.nonzero(on & (from_start >= 2))
    near = np.hypot(xs - start[0], ys - start[1]) <= reach + 1e-9
    order = np.lexsort((-np.hypot(xs - start[0], ys - start[1]), to_goal[ys, xs]))  # nearest the goal, then farther
    best = next(((int(xs[k]), int(ys[k])) for k in order if near[k] and in_sight(cells, start, (int(xs[k]), int(ys[k])),
                                                                                 clearance)), None)
    if best is None:
        return None
    if best == goal:
        return best, None
    points = []
    for dx, dy in ((0, 1), (1, 0), (0, -1), (-1, 0)):  # the legs on to a next cell of a shortest path
        nxt = (best[0] + dx, best[1] + dy)
        if not (0 <= nxt[0] < cells.shape[1] and 0 <= nxt[1] < cells.shape[0]) or not on[nxt[1], nxt[0]]:
            continue
        if to_goal[nxt[1], nxt[0]] != to_goal[best[1], best[0]] - 1:
            continue
        found = _farthest_on_leg(cells, start, best, nxt, reach, clearance, steps)
        if found is not None:
            points.append((found[0], nxt, found[1]))
    if not points:
        return best, None
    f, nxt, q = max(points, key=lambda t: t[0])
    return (best if f < 0.5 else nxt), q


@functools.lru_cache(maxsize=32)
def _geodesic_field(walls: bytes, shape: tuple[int, int], goal: Cell, per_cell: int) -> np.ndarray:
    """The Chebyshev geodesic distance (cells) from every lattice point to the goal's centre on a
    grid whose ``walls`` (``bool[y, x]`` as bytes) block; kept while the map stays the same."""
    grid = np.frombuffer(walls, dtype=bool).reshape(shape)
    field = chebyshev_field(grid, 1, (goal[0] + 0.5, goal[1] + 0.5), per_cell)
    field.flags.writeable = False
    return field


def farthest_on_geodesic(cells: np.ndarray, path: Sequence[Cell], reach: float, clearance: float,
                         per_cell: int = 4) -> tuple[Cell, np.ndarray] | None:
    """The subgoal of the ``geodesic`` rule: the straight move planned in the floor's metric.

    A point moving at most a fixed step per axis covers the Chebyshev (L-infinity) length of its
    route, so of the points a straight move from the centre of ``path[0]`` reaches in sight and
    within ``reach``, this takes the one whose move's Chebyshev length plus the Chebyshev geodesic
    on from it to the goal's centre (:mod:`ink.core.chebyshev`, through cells known free) is least;
    of equals, the one nearest the goal. Points lying on a geodesic cost the geodesic itself, so
    moves between them waste nothing, where a cut of the 4-connected path may. The candidates are
    the points of a lattice of ``per_cell`` a cell, off the cells' edges (which cell such a point
    is in is a matter of rounding).

    It applies only where a geodesic through known-free cells is as short as one with unknown
    cells passable (as D* Lite and A* plan), so that no unknown cell could shorten the way, and
    only to points in cells nearer the goal than the agent's on the 4-connected map the planner
    plans on: every straight move, of this rule or of the planned path's, then brings the agent
    nearer by that measure, so the two cannot send it to and fro (the rule and the planner may
    prefer different ways round a wall). Returns ``(cell, point)``, the cell the point lies in;
    ``None`` when it does not apply, when ``path`` (the agent's cell to the goal) is not a
    shortest 4-connected path with unknown cells passable (a planner probing for walls, BWTS,
    goes where its plan says), or when no point brings the agent a cell nearer the goal."""
    if len(path) < 3:
        return None
    start, goal = tuple(path[0]), tuple(path[-1])
    walls = cells == WALL
    to_goal = distance_field(walls, goal)
    if int(to_goal[start[1], start[0]]) != len(path) - 1:
        return None
    origin, k = _centre(start), per_cell
    at = (int(round(origin[1] * k)), int(round(origin[0] * k)))
    field = _geodesic_field((cells != FREE).tobytes(), cells.shape, goal, per_cell)
    here = field[at]
    if not np.isfinite(here) or here > _geodesic_field(walls.tobytes(), cells.shape, goal, per_cell)[at] + 1e-9:
        return None
    lo = np.maximum(np.floor((origin - reach) * k).astype(int), 0)
    hi = np.minimum(np.ceil((origin + reach) * k).astype(int), [field.shape[1] - 1, field.shape[0] - 1])
    jj, ii = np.mgrid[lo[1]:hi[1] + 1, lo[0]:hi[0] + 1]
    jj, ii = jj.ravel(), ii.ravel()
    points = np.stack([ii, jj], 1) / k
    rest = field[jj, ii]
    move = np.abs(points - origin).max(axis=1)
    # each point's cell (the grid's far edge clipped: points on an edge are left out anyway)
    cy, cx = np.minimum(jj // k, cells.shape[0] - 1), np.minimum(ii // k, cells.shape[1] - 1)
    ok = ((ii % k != 0) & (jj % k != 0) & np.isfinite(rest) & (rest <= here - 1.0)
          & (np.hypot(*(points - origin).T) <= reach + 1e-9)
          & (to_goal[cy, cx] < to_goal[start[1], start[0]])
          & (cells[cy, cx] == FREE))  # a point's own cell is swept: not known free, never in sight
    idx = np.flatnonzero(ok)
    for n in idx[np.lexsort((rest[idx], np.round(move[idx] + rest[idx], 9)))]:
        if point_in_sight(cells, start, points[n], clearance):
            return (int(points[n][0]), int(points[n][1])), points[n]
    return None


def cell_at(path: Sequence[Cell], i: int, point: np.ndarray) -> Cell:
    """The cell of ``path[i]`` and ``path[i + 1]`` that a point on the leg between their centres lies in."""
    a, b = _centre(path[i]), _centre(path[i + 1])
    return tuple(path[i]) if np.linalg.norm(point - a) < np.linalg.norm(point - b) else tuple(path[i + 1])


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


__all__ = ["cell_at", "farthest_in_sight", "farthest_on_geodesic", "farthest_on_shortest", "farthest_point_in_sight", "in_sight", "point_in_sight",
           "segment_square_distance", "swept_between", "swept_cells"]
