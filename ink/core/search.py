"""Shortest paths on 4-connected unit-cost grids: BFS fields (single and batched over worlds) and A*."""

from __future__ import annotations

import heapq
from collections import deque
from dataclasses import dataclass

import numpy as np

from ink.core.grid import DELTAS, Cell, manhattan, step

#: Distance of a cell that cannot reach the source.
UNREACHABLE = np.iinfo(np.int32).max // 4


def distance_field(walls: np.ndarray, source: Cell) -> np.ndarray:
    """BFS distance (in moves) from every cell to ``source`` in a known wall grid ``walls[y, x]``.

    Unreachable cells and walls get ``UNREACHABLE``.
    """
    h, w = walls.shape
    dist = np.full((h, w), UNREACHABLE, dtype=np.int32)
    sx, sy = source
    if walls[sy, sx]:
        return dist
    dist[sy, sx] = 0
    queue = deque([(sx, sy)])
    while queue:
        x, y = queue.popleft()
        d = dist[y, x] + 1
        for dx, dy in DELTAS:
            nx, ny = x + dx, y + dy
            if 0 <= nx < w and 0 <= ny < h and not walls[ny, nx] and dist[ny, nx] > d:
                dist[ny, nx] = d
                queue.append((nx, ny))
    return dist


def distance_fields(walls: np.ndarray, source: Cell) -> np.ndarray:
    """Batched BFS: ``walls`` is ``bool[n, H, W]``; returns ``int32[n, H, W]`` distances to ``source``.

    Vectorised over the world axis by wavefront expansion (one numpy pass per distance level).
    """
    n, h, w = walls.shape
    dist = np.full((n, h, w), UNREACHABLE, dtype=np.int32)
    sx, sy = source
    frontier = np.zeros((n, h, w), dtype=bool)
    frontier[:, sy, sx] = ~walls[:, sy, sx]
    free = ~walls
    seen = frontier.copy()
    level = 0
    while frontier.any():
        dist[frontier] = level
        grown = np.zeros_like(frontier)
        grown[:, 1:, :] |= frontier[:, :-1, :]
        grown[:, :-1, :] |= frontier[:, 1:, :]
        grown[:, :, 1:] |= frontier[:, :, :-1]
        grown[:, :, :-1] |= frontier[:, :, 1:]
        frontier = grown & free & ~seen
        seen |= frontier
        level += 1
    return dist


@dataclass
class PathResult:
    path: list[Cell]  # start .. goal inclusive; empty if no path
    expanded: int  # nodes popped and expanded

    @property
    def cost(self) -> float:
        return float(len(self.path) - 1) if self.path else float("inf")


def astar(
    passable: np.ndarray,
    start: Cell,
    goal: Cell,
    order: tuple[int, ...] = (0, 1, 2, 3),
) -> PathResult:
    """A* with the Manhattan heuristic on ``passable[y, x]`` (unit costs).

    Ties between equal f are broken toward larger g (deeper nodes), then by insertion order, and
    neighbours are generated in ``order``; so the returned path is deterministic.
    """
    h, w = passable.shape

    def ok(c: Cell) -> bool:
        return 0 <= c[0] < w and 0 <= c[1] < h and bool(passable[c[1], c[0]])

    if not ok(start) or not ok(goal):
        return PathResult([], 0)
    g = {start: 0}
    parent: dict[Cell, Cell] = {}
    counter = 0
    heap = [(manhattan(start, goal), 0, counter, start)]
    closed: set[Cell] = set()
    expanded = 0
    while heap:
        _, neg_g, _, cell = heapq.heappop(heap)
        if cell in closed:
            continue
        closed.add(cell)
        expanded += 1
        if cell == goal:
            path = [cell]
            while path[-1] != start:
                path.append(parent[path[-1]])
            return PathResult(path[::-1], expanded)
        gc = -neg_g + 1
        for a in order:
            nxt = step(cell, a)
            if ok(nxt) and gc < g.get(nxt, UNREACHABLE):
                g[nxt] = gc
                parent[nxt] = cell
                counter += 1
                heapq.heappush(heap, (gc + manhattan(nxt, goal), -gc, counter, nxt))
    return PathResult([], expanded)
