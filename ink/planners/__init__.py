"""Symbolic planners behind one interface (:class:`ink.planners.base.Planner`)."""

from __future__ import annotations

from typing import Any, Callable

from ink.planners.base import Decision, NoPathError, Planner


def _astar(**kw: Any) -> Planner:
    from ink.planners.astar import AStarPlanner

    return AStarPlanner(**kw)


def _dstar(**kw: Any) -> Planner:
    from ink.planners.dstar import DStarLite

    return DStarLite(**kw)


def _bwts(**kw: Any) -> Planner:
    """BWTS over a prior belief set (``belief=BeliefSet``), or InK-BWTS over generated ones (no belief)."""
    from ink.planners.bwts_planners import BWTSPlanner, InkBWTSPlanner

    restart = kw.pop("restart_prior", None)
    if restart is not None:  # a line-wall prior on a maze: restart from it at every new wall
        from ink.planners.bwts_planners import RestartingBWTSPlanner

        for generated_only in ("belief", "offsets", "sparse_beyond", "margin", "reuse"):
            kw.pop(generated_only, None)
        return RestartingBWTSPlanner(restart, **kw)
    if kw.get("belief") is None:
        kw.pop("belief", None)
        return InkBWTSPlanner(**kw)
    for generated_only in ("offsets", "sparse_beyond", "margin", "reuse"):
        kw.pop(generated_only, None)
    return BWTSPlanner(**kw)


def _exact(**kw: Any) -> Planner:
    from ink.planners.exact import ExactPlanner

    return ExactPlanner(**kw)


def _bamcp(**kw: Any) -> Planner:
    from ink.planners.bamcp import BAMCPPlanner

    return BAMCPPlanner(**kw)


def _fullgraph(**kw: Any) -> Planner:
    from ink.planners.fullgraph import FullGraphPlanner

    return FullGraphPlanner(**kw)


REGISTRY: dict[str, Callable[..., Planner]] = {"astar": _astar, "dstar": _dstar, "bwts": _bwts, "exact": _exact,
                                               "bamcp": _bamcp, "fullgraph": _fullgraph}


def make_planner(name: str, **kwargs: Any) -> Planner:
    """Build a planner by name; an unknown name lists the available ones."""
    if name not in REGISTRY:
        raise ValueError(f"unknown planner {name!r}; choose one of {sorted(REGISTRY)}")
    return REGISTRY[name](**kwargs)


__all__ = ["Decision", "NoPathError", "Planner", "REGISTRY", "make_planner"]
