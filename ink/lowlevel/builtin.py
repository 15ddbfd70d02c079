"""InK's own low levels, registered exactly as a plug-in registers its own (``ink.plugins``): each is a
:class:`~ink.plugins.LowLevelPlugin` named under ``[project.entry-points."ink.lowlevels"]`` in InK's
``pyproject.toml``. Their values live in ``conf/lowlevel/NAME.yaml``; their schemas in :mod:`ink.config`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ink import config as C
from ink.plugins import LowLevelPlugin


@dataclass(frozen=True)
class LowLevelTask:
    """What the factory tells a low level's ``build`` about the run: the env (a ``MazeEnv``), the
    env's schema object and the run's seeds (``lowlevel``: the controller's own draws; ``recovery``)."""

    env: Any
    env_conf: Any
    seeds: Any


def _scripted(lc: C.ScriptedConf, task: LowLevelTask) -> tuple[Any, Path | None]:
    from ink.lowlevel.continuous import ScriptedController

    ec = task.env_conf
    if ec.scripted is None:
        raise C.ConfigError(f"lowlevel=scripted drives the point envs only; env={ec.name} needs "
                            "lowlevel=policy (or the ant's lowlevel=ant)")
    gain = lc.gain if lc.gain is not None else ec.scripted.gain
    damping = lc.damping if lc.damping is not None else ec.scripted.damping
    return ScriptedController(gain, damping, task.env.velocity, lc.reach), None


def _sb3(lc: C.SB3Conf, task: LowLevelTask) -> tuple[Any, Path | None]:
    from ink.lowlevel.sb3 import SB3Controller

    try:
        controller = SB3Controller(lc.path, task.env, lc.reach, lc.activation)
    except ValueError as exc:
        raise C.ConfigError(f"lowlevel.path: {exc}") from None
    return controller, controller.path


def _policy(lc: C.PolicyConf, task: LowLevelTask) -> tuple[Any, Path | None]:
    from ink.lowlevel.policy import PolicyController, set_threads

    ec = task.env_conf
    set_threads(lc.threads)
    try:
        controller = PolicyController(lc.checkpoint or C.trained_env(ec), carrot=lc.carrot, stochastic=lc.stochastic,
                                      seed=task.seeds.lowlevel)
    except (FileNotFoundError, ValueError) as exc:
        raise C.ConfigError(f"lowlevel.checkpoint: {exc}") from None
    trained_on, here = controller.meta.get("env"), C.trained_env(ec)
    if trained_on is not None and trained_on != here:
        raise C.ConfigError(f"lowlevel.checkpoint: {controller.path.name} was trained on env={trained_on} "
                            f"(observations of {controller.net.n_in} values); this run is env={here}: "
                            f"use a checkpoint trained on {here} (the default: lowlevel.checkpoint=null)")
    return controller, controller.path


def _ant(lc: C.AntConf, task: LowLevelTask) -> tuple[Any, Path | None]:
    from ink.lowlevel.ant import AntController

    if task.env_conf.name != "antmaze":
        raise C.ConfigError(f"lowlevel=ant is the ant's (env=antmaze); env={task.env_conf.name} takes lowlevel=policy "
                            "or lowlevel=scripted")
    policy, checkpoint = _policy(lc, task)
    controller = AntController(policy, task.env.abstraction, lc, task.seeds.recovery)
    if lc.righting:
        from ink.lowlevel.righting import recovery

        try:
            controller.recovery = recovery(lc.righting, task.env.up_z, lc.right_below, lc.right_for, task.seeds.righting,
                                           lc.right_until)
        except (FileNotFoundError, ValueError) as exc:
            raise C.ConfigError(f"lowlevel.righting: {exc}") from None
    return controller, checkpoint


POLICY = LowLevelPlugin("policy", C.PolicyConf, _policy, "a shipped goal-conditioned policy (weights-only checkpoint)")
ANT = LowLevelPlugin("ant", C.AntConf, _ant, "the shipped PPO ant with its unsticking and righting")
ANT_STEADY = LowLevelPlugin("ant_steady", C.AntConf, _ant, "the slower ant that falls less on long walks")
SCRIPTED = LowLevelPlugin("scripted", C.ScriptedConf, _scripted, "a straight-line controller (point envs)")
SB3 = LowLevelPlugin("sb3", C.SB3Conf, _sb3, "a stable-baselines3 model trained elsewhere (its weights alone)")

__all__ = ["ANT", "ANT_STEADY", "POLICY", "SB3", "SCRIPTED", "LowLevelTask"]
