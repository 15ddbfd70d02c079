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


REGISTRY: dict[str, Callable[..., Planner]] = {"astar": _astar, "dstar": _dstar}


def make_planner(name: str, **kwargs: Any) -> Planner:
    """Build a planner by name; an unknown name lists the available ones."""
    if name not in REGISTRY:
        raise ValueError(f"unknown planner {name!r}; choose one of {sorted(REGISTRY)}")
    return REGISTRY[name](**kwargs)


__all__ = ["Decision", "NoPathError", "Planner", "REGISTRY", "make_planner"]
