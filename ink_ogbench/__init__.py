"""InK on OGBench (Park et al., ICLR 2025): its locomotion mazes as the env plug-in ``env=ogbench``
(:mod:`ink_ogbench.env`). It ships with InK but stays out of the library: it needs the ``ogbench``
extra (``pip install -c requirements.lock -e ".[ogbench]"``), which InK itself never imports.

    python -m ink.run env=ogbench env.layout=og_giant env.body=point env.task=1 lowlevel=scripted
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ink.config import ConfigError, ExecutorConf, MazeEnvConf, ScriptedGains
from ink.envs.layouts import Layout
from ink.plugins import EnvPlugin


@dataclass
class OGBenchConf(MazeEnvConf):
    """OGBench's locomotion mazes (``ink_ogbench/env.py``): ``layout`` one of og_arena, og_medium,
    og_large, og_giant, og_teleport; ``body`` point or ant; ``task`` 1 to 5 (OGBench's evaluation
    tasks) gives the start and goal unless ``start`` / ``goal`` say otherwise."""

    name: str = "ogbench"
    layout: str = "og_medium"
    body: str = "point"
    task: int = 1
    executor: ExecutorConf = field(default_factory=lambda: ExecutorConf(budget=200, stall_steps=30, min_progress=0.02))

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.body not in ("point", "ant"):
            raise ConfigError(f"env.body: OGBench's bodies here are point and ant, got {self.body!r}")
        if self.task < 1:
            raise ConfigError(f"env.task: OGBench's tasks are numbered from 1, got {self.task}")
        if self.body == "point" and self.scripted is None:
            self.scripted = ScriptedGains(gain=1.0, damping=0.0)


def _make(ec: OGBenchConf, layout: Layout) -> Any:
    from ink_ogbench import env

    return env.OGBenchMaze(str(ec.body), env.layout(layout.name, int(ec.task)) if layout.name.startswith(env.PREFIX)
                           else layout, resolution=ec.resolution)


PLUGIN = EnvPlugin("ogbench", OGBenchConf, _make, "OGBench's PointMaze / AntMaze (the ogbench extra): its mazes, bodies and tasks")
