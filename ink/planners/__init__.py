"""Symbolic planners behind one interface (:class:`ink.planners.base.Planner`).

Each planner is built from its config group's schema object (``ink.config``: ``conf/planner/*.yaml``
holds the values, once): :func:`planner_for` is what the factory (``ink.build``) calls;
:func:`make_planner` is the same from a name and changes (tests, notebooks), with every value
the run's defaults would give.
"""

from __future__ import annotations

from typing import Any, Callable

from ink.planners.base import Decision, NoPathError, Planner


def _astar(conf: Any, **_: Any) -> Planner:
    from ink.planners.astar import AStarPlanner

    return AStarPlanner(conf)


def _dstar(conf: Any, **_: Any) -> Planner:
    from ink.planners.dstar import DStarLite

    return DStarLite(conf)


def _bwts(conf: Any, *, belief: Any = None, seed: int, restart_prior: str | None = None, **_: Any) -> Planner:
    """BWTS over a prior belief set (``belief``: a BeliefSet), InK-BWTS over generated ones (none),
    or BWTS restarting from a line-wall family at every new wall (``restart_prior``: a maze)."""
    from ink.planners import bwts_planners as B

    if restart_prior is not None:
        return B.RestartingBWTSPlanner(conf, restart_prior, seed)
    if belief is None:
        return B.InkBWTSPlanner(conf, seed)
    return B.BWTSPlanner(conf, belief, seed)


def _exact(conf: Any, *, belief: Any, progress: Any = None, **_: Any) -> Planner:
    from ink.planners.exact import ExactPlanner

    return ExactPlanner(conf, belief, progress)


def _bamcp(conf: Any, *, seed: int, **_: Any) -> Planner:
    from ink.planners.bamcp import BAMCPPlanner

    return BAMCPPlanner(conf, seed)


def _fullgraph(conf: Any, **_: Any) -> Planner:
    from ink.planners.fullgraph import FullGraphPlanner

    return FullGraphPlanner(conf)


REGISTRY: dict[str, Callable[..., Planner]] = {"astar": _astar, "dstar": _dstar, "bwts": _bwts, "exact": _exact,
                                               "bamcp": _bamcp, "fullgraph": _fullgraph}


def planner_for(conf: Any, *, belief: Any = None, seed: int = 0, progress: Any = None,
                restart_prior: str | None = None) -> Planner:
    """The planner of a schema object; ``belief`` is its prior as a BeliefSet (the schema names it),
    ``seed`` the run's planner seed (used by the planners whose schema is ``seeded``)."""
    if conf.name not in REGISTRY:
        raise ValueError(f"unknown planner {conf.name!r}; choose one of {sorted(REGISTRY)}")
    return REGISTRY[conf.name](conf, belief=belief, seed=seed, progress=progress, restart_prior=restart_prior)


def make_planner(name: str, *, belief: Any = None, seed: int = 0, **changes: Any) -> Planner:
    """A planner by name with ``conf/planner/NAME.yaml``'s values and ``changes`` (checked by its
    schema); an unknown name lists the available ones."""
    from ink.config import planner_conf

    if name not in REGISTRY:
        raise ValueError(f"unknown planner {name!r}; choose one of {sorted(REGISTRY)}")
    return planner_for(planner_conf(name, **changes), belief=belief, seed=seed)


__all__ = ["Decision", "NoPathError", "Planner", "REGISTRY", "make_planner", "planner_for"]
