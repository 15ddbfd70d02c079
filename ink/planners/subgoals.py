"""The subgoal rule over a planned path (``planner.subgoals``).

- ``cell``: the next cell of the path (a 4-neighbour), as the planners decide.
- ``line_of_sight``: the farthest cell along the planned path that a straight move from the
  agent's cell reaches through cells known to be free, keeping ``planner.clearance`` cells from
  every other cell, and no farther than the low level was trained to reach
  (:func:`ink.core.sight.farthest_in_sight`).
- ``polyline``: as ``line_of_sight``, and then on along the path's polyline (centre to centre): the
  farthest point of the next leg in sight and in reach, in eighths of the leg
  (:func:`ink.core.sight.farthest_point_in_sight`); the low level drives to that point
  (``Decision.target``), and the cell it lies in is the subgoal.
- ``shortest``: as ``polyline``, over every shortest path rather than the one planned, when the
  planned path is a shortest one on the map with unknown cells passable (D* Lite's and A*'s are;
  a path that is not, such as BWTS probing for a wall, keeps the ``polyline`` rule): of the cells
  on some shortest path, known free, in sight and in reach, the one nearest the goal
  (:func:`ink.core.sight.farthest_on_shortest`). The cost of the plan from there is the plan's
  less the cells skipped, so the planner's choice of path is kept, only its tie among equals
  is taken for the straightest. Planning itself stays on the 4-connected graph: the
  planner is asked at every step as before, so bumps, knowledge updates and D* Lite's incremental
  repair are unchanged; only the subgoal handed to the low level moves along the path.
- ``geodesic``: the straight move planned in the metric the point env's actions are bounded in
  (at most a step per axis: Chebyshev): where the map knows a way as short as any with unknown
  cells passable, the point in sight and in reach whose move plus the Chebyshev geodesic on to
  the goal is least (:func:`ink.core.sight.farthest_on_geodesic`), in a cell nearer the goal on
  the planner's 4-connected map; elsewhere (most of a first goal) ``polyline``. A path shortest
  in cells is not the fastest in steps when a diagonal move costs what a straight one does, and
  the geodesic may pass a wall on the other side from the planned path.

Theta* (Nash et al. 2007) links a node to its parent's parent when in sight, during the search;
incremental Phi* (Nash, Koenig, Likhachev 2009) does so incrementally in unknown terrain; Field
D* (Ferguson and Stentz 2006) interpolates costs along cell edges. Here the line-of-sight test
is applied after the search, on the path the planner returned, and only through cells the map
knows are free: the move never enters an unknown cell it skips, so what it can find out (a bump)
is what a 4-connected move would, and D* keeps its own repair.
"""

from __future__ import annotations

from dataclasses import replace

from ink.core.grid import Cell, GridMap
from ink.core.sight import (cell_at, farthest_in_sight, farthest_on_geodesic, farthest_on_shortest,
                            farthest_point_in_sight, swept_between, swept_cells)
from ink.planners.base import Decision, Executed, Planner, notify


#: rules that look beyond the planned path first: ``(cell, point or None)`` or None, then ``polyline``
FINDERS = {"shortest": farthest_on_shortest, "geodesic": farthest_on_geodesic}


class LineOfSight:
    """A planner whose subgoal moves to the farthest cell of its planned path in sight; a decision
    without a path (BAMCP, exact, BWTS away from a strategy) is passed on as it is, and so is the
    decision after a straight move that did not arrive (told by ``observe``, the execution's end
    cell: the next move is one cell, so a low level that cannot make a long move still gets on),
    and the decision that would repeat, from the same cell, a straight move that did not arrive
    earlier in the goal (a stall teaches the map nothing, so it would be chosen again and again)."""

    def __init__(self, inner: Planner, reach: float, clearance: float, rule: str = "line_of_sight") -> None:
        """``reach``: knowledge cells, centre to centre (the low level's trained reach);
        ``clearance``: knowledge cells kept from cells not known free; ``rule``: ``line_of_sight``,
        ``polyline`` (the subgoal may be a point of the path's polyline beyond the farthest cell in
        sight, ``Decision.target``), ``shortest`` (the same over every shortest path) or
        ``geodesic`` (a point on a Chebyshev geodesic of the known map, else ``polyline``)."""
        self.inner, self.reach, self.clearance = inner, float(reach), float(clearance)
        self.rule, self.polyline = rule, rule in ("polyline", *FINDERS)
        self._finder = FINDERS.get(rule)  # the rule's own search for a subgoal, before the polyline rule
        self.name = inner.name
        self.skipped = 0  # decisions whose subgoal skipped cells of the path
        self.fell_back = 0  # decisions after a straight move that did not arrive: the next cell instead
        self._straight: Cell | None = None  # the subgoal of the last straight move
        self._missed = False  # the last straight move did not arrive (observe)
        self._move: tuple | None = None  # (from cell, subgoal, target) of the last straight move
        self._failed: set[tuple] = set()  # straight moves of this goal that did not arrive

    def __getattr__(self, name: str) -> object:
        """What the wrapper does not have is the inner planner's (BWTS's ``belief``, its counters)."""
        inner = self.__dict__.get("inner")
        if inner is None:  # not yet set (a copy or an unpickling in progress)
            raise AttributeError(name)
        return getattr(inner, name)

    def reset(self, knowledge: GridMap, start: Cell, goal: Cell) -> None:
        self.inner.reset(knowledge, start, goal)
        self._straight, self._missed, self._move = None, False, None
        self._failed = set()

    def observe(self, executed: Executed) -> None:
        self._missed = self._straight is not None and not executed.arrived
        if self._missed and self._move is not None:
            self._failed.add(self._move)
        self._straight, self._move = None, None
        notify(self.inner, executed)

    def decide(self, knowledge: GridMap, cell: Cell) -> Decision:
        d = self.inner.decide(knowledge, cell)
        missed, self._missed, self._straight = self._missed, False, None
        if missed:  # the low level stopped short of the last straight move (a stall, a timeout): one cell now
            self.fell_back += 1
            return d
        straight = self._straight_move(knowledge, cell, d)
        if straight is None:
            return d
        move = (cell, straight.subgoal, straight.target)
        if move in self._failed:  # it did not arrive from here before in this goal (a stall leaves the map
            self.fell_back += 1  # as it was, so the same move would be chosen again and again): one cell
            return d
        self.skipped += 1
        self._straight, self._move = straight.subgoal, move
        return straight

    def _straight_move(self, knowledge: GridMap, cell: Cell, d: Decision) -> Decision | None:
        """The decision with its subgoal moved along the path (or any shortest path), or None when
        no cell beyond the next is in sight."""
        if not d.path or d.path[0] != cell or len(d.path) < 3:
            return None
        found = None if self._finder is None else self._finder(knowledge.cells, d.path, self.reach, self.clearance)
        if found is None:
            if self.polyline:
                i, point = farthest_point_in_sight(knowledge.cells, d.path, self.reach, self.clearance)
            else:
                i, point = farthest_in_sight(knowledge.cells, d.path, self.reach, self.clearance), None
            if point is None and i <= 1:
                return None
            # a point of the leg beyond path[i]: the cell it lies in is the subgoal
            found = (tuple(d.path[i]) if point is None else cell_at(d.path, i, point)), point
        sub, point = found
        if point is None:
            return replace(d, subgoal=sub, crossed=swept_cells(cell, sub, 0.0, knowledge.shape))
        return replace(d, subgoal=sub, crossed=swept_between(cell, point, knowledge.shape),
                       target=(float(point[0]), float(point[1])))


def reach_in_cells(reach: float, resolution: int) -> float:
    """A low level's reach in maze cells as knowledge cells (``resolution`` of them a maze cell)."""
    return float(reach) * int(resolution)


__all__ = ["LineOfSight", "reach_in_cells"]
