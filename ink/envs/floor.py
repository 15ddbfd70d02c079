"""The point env's physical floor: the fewest steps any controller could take between two cells.

An action of :class:`ink.envs.pointenv.PointEnv` moves the point at most ``step`` (1) world unit
per axis, so ``n`` steps cover at most ``n`` in the Chebyshev (L-infinity) metric; among the walls
the fewest steps from a start to a goal are therefore at least the Chebyshev *geodesic* length
``L`` between them (the shortest path that stays out of the wall cells), less the goal radius
``r`` (a point within ``r`` of the goal is within ``r`` of it in L-infinity too):

    floor = ceil((L - r) / step), at least 0.

``L`` is computed by :mod:`ink.core.chebyshev` on a lattice of ``per_unit`` points per world
unit laid over the maze (a maze cell is ``resize`` world units; cell centres and wall edges are
lattice points), 8-connected, along the walls' faces but never through them or between two walls
that meet at a corner. Because the walls' edges lie on the lattice, the answer does not change
with a finer lattice (a test checks ``per_unit`` 1, 2 and 4 on the shipped mazes). Action noise
is left out: the floor is that of a noiseless, perfect controller.
"""

from __future__ import annotations

import math


def floor_steps(length: float, radius: float, step: float = 1.0) -> int:
    """The fewest steps that can end within ``radius`` of a goal ``length`` (Chebyshev, world
    units) away, at most ``step`` per axis a step; ``-1`` when it cannot be reached."""
    if not math.isfinite(length):
        return -1
    return max(0, math.ceil((length - radius) / step - 1e-9))


__all__ = ["floor_steps"]
