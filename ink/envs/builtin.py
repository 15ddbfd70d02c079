"""InK's continuous envs, registered as a plug-in registers its own (``ink.plugins``): each is an
:class:`~ink.plugins.EnvPlugin` named under ``[project.entry-points."ink.envs"]`` in InK's
``pyproject.toml``. Their values live in ``conf/env/NAME.yaml``; their schemas in :mod:`ink.config`.
"""

from __future__ import annotations

from typing import Any

from ink import config as C
from ink.envs.layouts import Layout
from ink.plugins import EnvPlugin


def _pointenv(ec: C.PointEnvConf, layout: Layout) -> Any:
    from ink.envs.pointenv import PointEnv

    return PointEnv(layout, ec.resize, ec.noise, ec.substeps, resolution=ec.resolution)


def _pointmaze(ec: C.MazeEnvConf, layout: Layout) -> Any:
    from ink.envs.mujoco import PointMaze

    return PointMaze(layout, resolution=ec.resolution)


def _antmaze(ec: C.MazeEnvConf, layout: Layout) -> Any:
    from ink.envs.mujoco import AntMaze

    return AntMaze(layout, resolution=ec.resolution)


POINTENV = EnvPlugin("pointenv", C.PointEnvConf, _pointenv, "the noisy point env (numpy)")
POINTMAZE = EnvPlugin("pointmaze", C.MazeEnvConf, _pointmaze, "gymnasium-robotics PointMaze v3 on an InK layout")
ANTMAZE = EnvPlugin("antmaze", C.MazeEnvConf, _antmaze, "gymnasium-robotics AntMaze v5 on an InK layout")

__all__ = ["ANTMAZE", "POINTENV", "POINTMAZE"]
