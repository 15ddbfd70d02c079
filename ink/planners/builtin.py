"""InK's own planners, registered exactly as a plug-in registers its own (``ink.plugins``): each is
a :class:`~ink.plugins.PlannerPlugin` named under ``[project.entry-points."ink.planners"]`` in
InK's ``pyproject.toml``. Their values live in ``conf/planner/NAME.yaml``; their schemas in
:mod:`ink.config`.
"""

from __future__ import annotations

from typing import Any

from ink import config as C
from ink.planners.base import Planner, Task
from ink.plugins import PlannerPlugin

#: line-wall families (W_h, W_v, W_hv): on a maze, none of whose worlds they are, BWTS restarts from
#: the family at every new wall instead of reasoning over it as the maze's prior
LINE_WALL_PRIORS = ("h", "v", "hv")


def _astar(conf: C.PathPlannerConf, task: Task) -> Planner:
    from ink.planners.astar import AStarPlanner

    return AStarPlanner(conf)


def _dstar(conf: C.PathPlannerConf, task: Task) -> Planner:
    from ink.planners.dstar import DStarLite

    return DStarLite(conf)


def _bwts(conf: C.BWTSConf, task: Task) -> Planner:
    """BWTS over a prior belief set, InK-BWTS over generated ones (``belief: null``), or, on a maze
    with a line-wall prior, BWTS restarting from that family at every new wall."""
    side = max(task.shape)
    if conf.belief is None and min(conf.offsets) >= side:  # InK-BWTS's generated walls: none that far fits the map
        raise C.ConfigError(f"planner.offsets: {list(conf.offsets)} on a {task.shape[1]} x {task.shape[0]} map: give at "
                            f"least one wall offset < {side} cells (no wall that far from the path fits, so no belief set)")
    if conf.belief is None and conf.margin > side:  # the box is clamped to the map: a margin past its side says nothing more
        raise C.ConfigError(f"planner.margin: {conf.margin} cells on a {task.shape[1]} x {task.shape[0]} map: give at most "
                            f"{side} (a margin of {side} already boxes the whole map)")
    from ink.planners import bwts_planners as B

    if task.env != "grid" and conf.belief in LINE_WALL_PRIORS:
        return B.RestartingBWTSPlanner(conf, conf.belief, task.seed)
    belief = task.prior()
    return B.InkBWTSPlanner(conf, task.seed) if belief is None else B.BWTSPlanner(conf, belief, task.seed)


def _exact(conf: C.ExactConf, task: Task) -> Planner:
    from ink.planners.exact import ExactPlanner

    return ExactPlanner(conf, task.prior(), task.progress("exact search", conf.node_budget) if task.progress else None)


def _bamcp(conf: C.BAMCPConf, task: Task) -> Planner:
    from ink.planners.bamcp import BAMCPPlanner

    return BAMCPPlanner(conf, task.seed, task.prior())


def _fullgraph(conf: C.FullGraphConf, task: Task) -> Planner:
    from ink.planners.fullgraph import FullGraphPlanner

    return FullGraphPlanner(conf)


ASTAR = PlannerPlugin("astar", C.PathPlannerConf, _astar, "A*: shortest path on the map (unknown = free), replanned from scratch")
DSTAR = PlannerPlugin("dstar", C.PathPlannerConf, _dstar, "D* Lite: the same paths, repaired incrementally")
BWTS = PlannerPlugin("bwts", C.BWTSConf, _bwts, "BWTS / InK-BWTS: MCTS over (cell, belief set) with strategic rollouts")
EXACT = PlannerPlugin("exact", C.ExactConf, _exact, "the exact optimum C* over a prior belief set")
BAMCP = PlannerPlugin("bamcp", C.BAMCPConf, _bamcp, "BAMCP: per-cell priors, no structure")
FULLGRAPH = PlannerPlugin("fullgraph", C.FullGraphConf, _fullgraph, "explore the whole graph, then shortest paths")
SORB = PlannerPlugin("sorb", C.SorbConf, None, "SoRB: a graph over replay-buffer states (its own loop, point envs)")

__all__ = ["ASTAR", "BAMCP", "BWTS", "DSTAR", "EXACT", "FULLGRAPH", "LINE_WALL_PRIORS", "SORB"]
