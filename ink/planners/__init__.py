"""Symbolic planners behind one interface (:class:`ink.planners.base.Planner`).

Every planner, InK's own and a plug-in's, is a :class:`ink.plugins.PlannerPlugin` found through
the ``ink.planners`` entry points (:mod:`ink.plugins`; the built-ins: :mod:`ink.planners.builtin`).
:func:`planner_for` is what the factory (``ink.build``) calls; :func:`make_planner` is the same from
a name and changes (tests, notebooks), with every value the run's defaults would give.
"""

from __future__ import annotations

from typing import Any

from ink.planners.base import Decision, NoPathError, Planner, Task


def planner_for(conf: Any, task: Task) -> Planner:
    """The planner of a schema object (``conf.name`` names its plug-in) for ``task``."""
    from ink.config import ConfigError
    from ink.plugins import find

    found = find(conf.name)
    if found.plugin.build is None:
        raise ConfigError(f"planner={conf.name} does not plan on the knowledge map (it runs its own loop); "
                          "it cannot be built as a map planner")
    return found.plugin.build(conf, task)


def make_planner(name: str, *, belief: Any = None, seed: int = 0, shape: tuple[int, int] = (10, 10),
                 start: tuple[int, int] = (0, 0), goal: tuple[int, int] = (9, 9), **changes: Any) -> Planner:
    """A planner by name with its defaults (``conf/planner/NAME.yaml`` or its schema's) and
    ``changes`` (checked by its schema); ``belief`` is the BeliefSet its prior stands for."""
    from ink.config import planner_conf

    conf = planner_conf(name, **changes)
    return planner_for(conf, Task("grid", shape, start, goal, seed, 1.0, prior=lambda: belief))


__all__ = ["Decision", "NoPathError", "Planner", "Task", "make_planner", "planner_for"]
