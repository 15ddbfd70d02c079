"""Config schemas: Hydra structured configs for the run and every config group.

The values (the defaults a user sees and overrides) live once, in ``conf/*.yaml``; the dataclasses
here give their types, so Hydra rejects ``planner.c_e=abc`` before anything runs and names the
key, and their ``__post_init__`` checks values (``goals >= 1``, ``c_e > 0``, ...). A YAML file
selects its schema with ``defaults: [/schema/<group>/<name>@_here_, _self_]``.

:func:`validate` turns a composed config into these objects (running the value checks); a
:class:`ConfigError` is a user error: ``ink.run`` prints it in one or two lines, without a
traceback, and exits with :data:`ink.loop.outcome.EXIT_USAGE`.

Every schema is in this one module (about 510 lines): every key a user can set, its type and its
check, read in one place beside ``conf/``'s values; :func:`compose` composes ``conf/`` with them as a
run does, and :func:`planner_conf` gives one planner's settings from that composition.
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, Optional, Sequence, Union

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf

TIE_ORDERS = "the four letters U, R, D, L in any order, e.g. URDL"
#: BWTS's strategic rollouts: the targets a strategy heads for, and its sweep rules (ink.planners.rollouts)
ROLLOUT_TARGETS = ("goal", "left_mid", "right_mid", "bottom_mid", "top_mid")
ROLLOUT_SWEEPS = ("left", "right")


class ConfigError(ValueError):
    """A config value is wrong; the message says which key and how to fix it."""


def _check(ok: bool, key: str, message: str) -> None:
    if not ok:
        raise ConfigError(f"{key}: {message}")


def _cell(value: Any, key: str, optional: bool = False) -> None:
    if value is None and optional:
        return
    _check(value is not None and len(value) == 2, key,
           f"expected two integers [x, y] (column, row), got {_show(value)}")


def _prior(name: str) -> bool:
    from pathlib import Path

    from ink.core.belief import PRIORS

    return name in PRIORS or Path(name).is_file()


#: planner.subgoals (ink.planners.subgoals)
SUBGOAL_RULES = ("cell", "line_of_sight", "polyline", "shortest", "geodesic")


def _subgoal_rule(subgoals: str, clearance: float) -> None:
    _check(subgoals in SUBGOAL_RULES, "planner.subgoals",
           f"use {', '.join(SUBGOAL_RULES)}, got {subgoals!r} (its default is the env's env.subgoals)")
    _check(0 <= clearance < 1, "planner.clearance", f"must be in [0, 1) cells, got {clearance}")


def _show(value: Any) -> str:
    return repr(value) if value is None or isinstance(value, (str, int, float)) else str(list(value))


# -- planners -------------------------------------------------------------------------------------


@dataclass
class PathPlannerConf:
    """A* (replanning from scratch) and D* Lite: shortest paths on the map, unknown = free."""

    name: str = MISSING
    tie: str = MISSING
    subgoals: str = MISSING  # cell, or line_of_sight: the farthest path cell a straight move reaches (ink.planners.subgoals)
    clearance: float = MISSING  # line_of_sight: knowledge cells kept from every cell not known free

    def __post_init__(self) -> None:
        _check(sorted(self.tie) == sorted("URDL"), "planner.tie", f"{self.tie!r} is not a tie order: use {TIE_ORDERS}")
        _subgoal_rule(self.subgoals, self.clearance)


@dataclass
class FullGraphConf(PathPlannerConf):
    """The non-InK protocol: explore the whole graph first (``explore_budget`` decisions at most)."""

    explore_budget: Optional[int] = MISSING

    def __post_init__(self) -> None:
        super().__post_init__()
        _check(self.explore_budget is None or self.explore_budget >= 0, "planner.explore_budget",
               f"must be >= 0 decisions or null (explore until the graph is complete), got {self.explore_budget}")


def _weights(spec: Optional[str]) -> None:
    """planner.weights: a weighting rule of :mod:`ink.core.weighting`, or null."""
    if spec is None:
        return
    from ink.core.weighting import WeightingError, parse

    try:
        parse(str(spec))
    except WeightingError as exc:
        raise ConfigError(f"planner.weights: {exc}") from None


@dataclass
class BWTSConf:
    name: str = MISSING
    belief: Optional[str] = MISSING
    weights: Optional[str] = None  # the worlds' prior weights (ink.core.weighting): null = the prior's own (a prior file's weight lines), else uniform
    subgoals: str = MISSING  # cell, or line_of_sight where BWTS follows a path (a rollout strategy)
    clearance: float = MISSING
    iterations: int = MISSING
    rebuild_iterations: int = MISSING
    c_e: float = MISSING
    chance_rule: str = MISSING
    rollout_targets: list[str] = MISSING
    rollout_sweeps: list[str] = MISSING
    offsets: list[int] = MISSING
    sparse_beyond: int = MISSING
    margin: int = MISSING
    reuse: bool = MISSING
    backend: str = MISSING

    def __post_init__(self) -> None:
        _subgoal_rule(self.subgoals, self.clearance)
        _weights(self.weights)
        _check(self.backend in ("auto", "c", "python"), "planner.backend",
               f"use auto (compiled where built), c or python, got {self.backend!r}")
        _check(self.iterations >= 1, "planner.iterations", f"must be >= 1, got {self.iterations}")
        _check(self.rebuild_iterations >= 1, "planner.rebuild_iterations", f"must be >= 1, got {self.rebuild_iterations}")
        _check(0 < self.c_e < float("inf"), "planner.c_e", f"the LCB exploration constant must be > 0 and finite, got {self.c_e}")
        _check(self.sparse_beyond >= 0, "planner.sparse_beyond",
               f"cells from the path beyond which every other opening is kept: must be >= 0, got {self.sparse_beyond}")
        _check(self.margin >= 0, "planner.margin", f"cells around the A* path's box must be >= 0, got {self.margin}")
        _check(self.chance_rule in ("sample", "deterministic"), "planner.chance_rule",
               f"use 'sample' or 'deterministic', got {self.chance_rule!r}")
        _check(self.belief is None or _prior(self.belief), "planner.belief",
               f"use null (InK-BWTS, generated belief sets), a prior (h, v, hv, w3) or a prior file; got {self.belief!r}")
        _check(len(self.rollout_targets) > 0 and len(self.rollout_sweeps) > 0, "planner.rollout_targets",
               "BWTS needs at least one rollout target and one sweep")
        for key, given, known in (("rollout_targets", self.rollout_targets, ROLLOUT_TARGETS),
                                  ("rollout_sweeps", self.rollout_sweeps, ROLLOUT_SWEEPS)):
            bad = [v for v in given if v not in known]
            _check(not bad, f"planner.{key}", f"unknown {', '.join(map(repr, bad))}; choose from {', '.join(known)}")
        _check(len(self.offsets) > 0 and min(self.offsets) >= 1, "planner.offsets",
               f"wall offsets must be >= 1 cell, got {list(self.offsets)}")


@dataclass
class BAMCPConf:
    name: str = MISSING
    belief: Optional[str] = None  # transitions=worlds: the belief set whose worlds it samples (h, v, hv, w3, a prior file)
    weights: Optional[str] = None  # transitions=worlds: their prior weights (as planner=bwts's)
    prior: float = MISSING
    simulations: int = MISSING
    exploration: float = MISSING
    horizon: int = MISSING
    transitions: str = MISSING
    rollout: str = MISSING
    keep_tree: bool = MISSING

    def __post_init__(self) -> None:
        _check(self.transitions in ("cell", "attempt", "worlds"), "planner.transitions",
               f"use cell, attempt or worlds, got {self.transitions!r}")
        _check((self.transitions == "worlds") == (self.belief is not None), "planner.belief",
               "transitions=worlds samples the worlds of a belief set: give both (planner.transitions=worlds "
               f"planner.belief=h), or neither; got transitions={self.transitions}, belief={self.belief}")
        _weights(self.weights)
        _check(self.rollout in ("random", "shortest"), "planner.rollout", f"use random or shortest, got {self.rollout!r}")
        _check(0.0 < self.prior <= 1.0, "planner.prior", f"p(free) of an unknown cell must be in (0, 1], got {self.prior} "
               "(0 believes every unknown cell a wall: no plan would leave the known cells, and the run would go on to its step cap)")
        _check(self.simulations >= 1, "planner.simulations", f"must be >= 1, got {self.simulations}")
        _check(self.exploration >= 0, "planner.exploration", f"the UCT constant must be >= 0, got {self.exploration}")
        _check(self.horizon >= 1, "planner.horizon", f"must be >= 1, got {self.horizon}")


@dataclass
class SorbConf:
    """SoRB, the non-InK state graph (:mod:`ink.loop.sorb`): exploration budget, graph size, MaxDist."""

    name: str = MISSING
    explore_samples: int = MISSING
    explore_reach: float = MISSING
    nodes: int = MISSING
    max_distance: float = MISSING
    prune_failed: bool = MISSING

    def __post_init__(self) -> None:
        _check(self.explore_samples >= 1, "planner.explore_samples", f"must be >= 1 env step, got {self.explore_samples}")
        _check(self.explore_reach > 0, "planner.explore_reach", f"must be > 0 cells, got {self.explore_reach}")
        _check(self.nodes >= 2, "planner.nodes", f"the graph needs >= 2 states, got {self.nodes}")
        _check(self.max_distance > 0, "planner.max_distance", f"must be > 0 steps, got {self.max_distance}")


@dataclass
class ExactConf:
    name: str = MISSING
    belief: str = MISSING
    weights: Optional[str] = None  # the worlds' prior weights (as planner=bwts's): the optimum C*_w under them
    node_budget: int = MISSING
    seconds_budget: float = MISSING

    def __post_init__(self) -> None:
        _check(_prior(self.belief), "planner.belief", f"the exact solver needs a prior (h, v, hv, w3 or a prior file); got {self.belief!r}")
        _weights(self.weights)
        _check(self.node_budget >= 1, "planner.node_budget", f"must be >= 1, got {self.node_budget}")
        _check(self.seconds_budget > 0, "planner.seconds_budget", f"must be > 0 seconds, got {self.seconds_budget}")


# -- environments ---------------------------------------------------------------------------------


@dataclass
class GridEnvConf:
    name: str = MISSING
    world: str = MISSING
    map_file: Optional[str] = MISSING
    shape: list[int] = MISSING
    start: list[int] = MISSING
    goal: list[int] = MISSING

    def __post_init__(self) -> None:
        _check(len(self.shape) == 2 and min(self.shape) >= 1, "env.shape", f"expected [rows, columns] >= 1, got {list(self.shape)}")
        _cell(self.start, "env.start")
        _cell(self.goal, "env.goal")


@dataclass
class ExecutorConf:
    """How long a continuous low level may try one subgoal (the env's time scale; the defaults here
    and in the env schemas below are the point env's, ``conf/env/pointenv.yaml``, so that an env
    plug-in's schema only names what differs)."""

    budget: int = 200
    stall_steps: int = 30
    min_progress: float = 0.02  # cells: nearer the subgoal than the best so far by less is no progress
    handover: float = 0.0  # cells: a subgoal on the way (not the goal) counts as reached this near its centre,
    #                        and the next is handed over without stopping; 0: at lowlevel.radius, as the goal

    def __post_init__(self) -> None:
        _check(0 <= self.handover < 0.5, "env.executor.handover",
               f"must be >= 0 and < 0.5 cells (inside the subgoal's cell), got {self.handover}")
        _check(self.budget >= 1, "env.executor.budget", f"must be >= 1 step, got {self.budget}")
        _check(self.stall_steps >= 1, "env.executor.stall_steps", f"must be >= 1 step, got {self.stall_steps}")
        _check(self.min_progress >= 0, "env.executor.min_progress", f"must be >= 0 cells, got {self.min_progress}")


@dataclass
class ScriptedGains:
    """``lowlevel=scripted``'s straight line on this env: action = gain (target - position) - damping velocity."""

    gain: float = 1.0
    damping: float = 0.0


@dataclass
class MazeEnvConf:
    """A continuous maze (point env, PointMaze, AntMaze) on a layout."""

    name: str = MISSING
    layout: str = "four_rooms"
    resolution: int = 1
    start: Optional[list[int]] = None
    goal: Optional[list[int]] = None
    executor: ExecutorConf = field(default_factory=ExecutorConf)
    scripted: Optional[ScriptedGains] = None  # point envs: what a straight-line controller needs
    subgoals: str = "cell"  # the path planners' default planner.subgoals on this env (their configs read it)

    def __post_init__(self) -> None:
        _check(self.subgoals in SUBGOAL_RULES, "env.subgoals", f"use {', '.join(SUBGOAL_RULES)}, got {self.subgoals!r}")
        _check(self.resolution >= 1, "env.resolution", f"knowledge cells per maze cell must be >= 1, got {self.resolution}")
        _cell(self.start, "env.start", optional=True)
        _cell(self.goal, "env.goal", optional=True)


@dataclass
class PointEnvConf(MazeEnvConf):
    """The point env (``ink.envs.pointenv.PointEnv``); its body can be driven by ``lowlevel=scripted``."""

    executor: ExecutorConf = field(default_factory=lambda: ExecutorConf(handover=0.45))
    scripted: Optional[ScriptedGains] = field(default_factory=ScriptedGains)
    subgoals: str = "polyline"  # it drives to a point a few cells off (executor.handover)
    resize: int = 2
    noise: float = 0.1
    substeps: int = 10  # integration substeps of a step (walls checked at each)

    def __post_init__(self) -> None:
        super().__post_init__()
        _check(self.resize > 0, "env.resize", f"world units per maze cell must be > 0, got {self.resize}")
        _check(0 <= self.noise <= 1, "env.noise", f"the action noise std must be in [0, 1] (actions are clipped to "
               f"[-1, 1]: beyond 1 an action is mostly noise), got {self.noise}")
        _check(self.substeps >= 1, "env.substeps", f"must be >= 1, got {self.substeps}")


def trained_env(ec: Any) -> str:
    """What a low level's checkpoint records as the env it was trained on, and the checkpoint a
    run takes by default: the env's name, and its body where the env has several (OGBench's:
    ``ogbench_point``, ``ogbench_ant``)."""
    body = getattr(ec, "body", None)
    return f"{ec.name}_{body}" if body else str(ec.name)


# -- low levels -----------------------------------------------------------------------------------


@dataclass
class PolicyConf:
    """A pretrained goal-conditioned policy (weights-only checkpoint)."""

    name: str = MISSING
    checkpoint: Optional[str] = MISSING
    radius: float = MISSING
    carrot: Optional[float] = MISSING
    stochastic: bool = MISSING
    threads: int = MISSING  # torch's threads for the policy's inference (process-wide)

    def __post_init__(self) -> None:
        _check(self.radius > 0, "lowlevel.radius", f"must be > 0 cells, got {self.radius}")
        _check(self.carrot is None or self.carrot > 0, "lowlevel.carrot", f"must be > 0 cells or null, got {self.carrot}")
        _check(self.threads >= 1, "lowlevel.threads", f"must be >= 1 thread, got {self.threads}")


@dataclass
class AntConf(PolicyConf):
    """The ant's policy, its unsticking (``ink.lowlevel.ant``) and its righting (``ink.lowlevel.righting``)."""

    unstick_after: int = MISSING  # steps without progress toward the aim before ...
    unstick_steps: int = MISSING  # ... this many steps of the walker aimed half a cell off at random (0: never)
    min_progress: float = MISSING  # cells: a step nearer the target than the best by less is no progress
    righting: Optional[str] = MISSING  # the righting policy (a train.task=right checkpoint), or null: a fall ends the run
    right_below: float = MISSING  # the righting policy takes the body when its up-z drops below this ...
    right_until: float = MISSING  # ... and hands it back once it stands (up-z at least this, 20 steps) ...
    right_for: int = MISSING  # ... and the run fails when it has not stood up after this many steps

    def __post_init__(self) -> None:
        super().__post_init__()
        _check(0.0 < self.right_below < self.right_until <= 1.0, "lowlevel.right_below",
               f"need 0 < right_below < right_until <= 1 (up-z: hand-over below, hand back above), got "
               f"{self.right_below} / {self.right_until}")
        _check(self.right_for >= 1, "lowlevel.right_for", f"must be >= 1 step, got {self.right_for}")
        _check(self.unstick_steps >= 0 and self.unstick_after >= 1, "lowlevel.unstick_steps",
               f"need unstick_steps >= 0 and unstick_after >= 1, got {self.unstick_steps} / {self.unstick_after}")
        _check(self.min_progress >= 0, "lowlevel.min_progress", f"must be >= 0 cells, got {self.min_progress}")


@dataclass
class ScriptedConf:
    name: str = MISSING
    radius: float = MISSING
    reach: float = MISSING  # maze cells: the farthest subgoal it is sent to (planner.subgoals=line_of_sight)
    gain: Optional[float] = MISSING  # null: the env's (env.scripted)
    damping: Optional[float] = MISSING

    def __post_init__(self) -> None:
        _check(self.radius > 0, "lowlevel.radius", f"must be > 0 cells, got {self.radius}")
        _check(self.reach >= 1, "lowlevel.reach", f"must be >= 1 cell, got {self.reach}")


@dataclass
class SB3Conf:
    """A stable-baselines3 model trained elsewhere on gymnasium-robotics' goal-conditioned maze
    (``ink.lowlevel.sb3``; its weights alone are read)."""

    name: str = MISSING
    path: str = MISSING  # the model's .zip (SB3's model.save)
    radius: float = MISSING
    reach: float = MISSING  # maze cells: the farthest subgoal it is sent (planner.subgoals=line_of_sight)
    activation: Optional[str] = MISSING  # null: SB3's default of the algorithm (relu: SAC, TD3; tanh: PPO, A2C)

    def __post_init__(self) -> None:
        _check(bool(self.path) and Path(self.path).is_file(), "lowlevel.path",
               f"no model file {self.path!r}: give the .zip an SB3 model.save wrote (e.g. examples/sb3_pointmaze/train.py)")
        _check(self.radius > 0, "lowlevel.radius", f"must be > 0 cells, got {self.radius}")
        _check(self.reach >= 1, "lowlevel.reach", f"must be >= 1 cell, got {self.reach}")
        _check(self.activation in (None, "relu", "tanh"), "lowlevel.activation", f"use null, relu or tanh, got {self.activation!r}")


# -- the run --------------------------------------------------------------------------------------


@dataclass
class RunConfig:
    """The run. Its three groups are typed ``Any`` for OmegaConf, which cannot type a field as a
    union of structured configs; :func:`validate` gives each as its option's schema object (a
    :data:`PlannerConf`, :data:`EnvConf`, :data:`LowLevelConf`: each YAML selects its schema, and
    a test checks every option), which is what the factory dispatches on."""

    planner: Any = MISSING  # PlannerConf
    env: Any = MISSING  # EnvConf
    lowlevel: Any = MISSING  # LowLevelConf
    seed: int = MISSING
    goals: int = MISSING
    revisit: bool = MISSING
    step_cap: Optional[int] = MISSING
    logs_dir: str = MISSING
    trace_name: str = MISSING
    rrd: bool = MISSING
    visual: bool = True  # a default: configs recorded before it (trace schema v6) have no such key

    def __post_init__(self) -> None:
        _check(self.goals >= 1, "goals", f"the number of goals in sequence must be >= 1, got {self.goals}")
        _check(self.step_cap is None or self.step_cap >= 1, "step_cap",
               f"high-level actions per goal must be >= 1 (or null = 10 x cells), got {self.step_cap}")
        _check(self.seed >= 0, "seed", f"must be a non-negative integer, got {self.seed}")
        _check(self.trace_name.endswith(".mcap") and len(self.trace_name) > len(".mcap") and "/" not in self.trace_name
               and "\\" not in self.trace_name and not self.trace_name.startswith("."), "trace_name",
               f"must be a plain file name ending in .mcap (not hidden, no directory), e.g. trace.mcap; got {self.trace_name!r}")
        _check(bool(self.logs_dir.strip()), "logs_dir",
               "must name a directory, e.g. logs_dir=logs (an empty one would put the runs at the file system's root)")
        _check(_can_make_dir(self.logs_dir), "logs_dir",
               f"cannot make or write the directory {self.logs_dir!r} (a file is in its way, or no permission)")


def _can_make_dir(path: str) -> bool:
    """Whether ``path`` is, or can be made as, a writable directory (nothing is created)."""
    p = Path(path).absolute()
    existing = next((q for q in (p, *p.parents) if q.exists()), None)
    return existing is not None and existing.is_dir() and os.access(existing, os.W_OK | os.X_OK)


#: the schema objects a run's groups are (RunConfig.planner, .env, .lowlevel)
PlannerConf = Union[PathPlannerConf, FullGraphConf, BWTSConf, BAMCPConf, ExactConf, SorbConf]
EnvConf = Union[GridEnvConf, MazeEnvConf, PointEnvConf]
LowLevelConf = Union[PolicyConf, AntConf, ScriptedConf, SB3Conf]

#: the config groups whose options are plug-ins (ink.plugins: InK's own are registered there as anyone's are)
GROUPS = ("planner", "env", "lowlevel")
#: the schemas that are no plug-in's: the grid world (it has no low level) and the maze schema the
#: MuJoCo envs' YAMLs select
SCHEMAS: dict[str, dict[str, type]] = {"env": {"grid": GridEnvConf, "maze": MazeEnvConf}}


def schemas(group: str) -> dict[str, type]:
    """Option name -> schema dataclass of a config group: its registered plug-ins' and :data:`SCHEMAS`'."""
    from ink.plugins import registry

    return {**SCHEMAS.get(group, {}), **{name: found.plugin.schema for name, found in registry(group).items()}}


CONF_DIR = Path(__file__).resolve().parent.parent / "conf"  # config.yaml and its groups


def schema_named(class_name: str) -> type | None:
    """The schema dataclass of that class name (a built-in's or a plug-in's), or None."""
    for group in GROUPS:
        for schema in schemas(group).values():
            if schema.__name__ == class_name:
                return schema
    return globals().get(class_name)


def group_option_names(group: str) -> list[str]:
    """The options of a config group (``conf/<group>/*.yaml`` and every registered plug-in), sorted."""
    from ink.plugins import registry

    return sorted({p.stem for p in (CONF_DIR / group).glob("*.yaml")} | set(registry(group)))


def group_options(group: str) -> str:
    """The options of a config group, comma-separated (``--help``'s ``ink.options`` resolver)."""
    return ", ".join(group_option_names(group))


_REGISTERED = False


def register() -> None:
    """Put the schemas in Hydra's ConfigStore (once a process): ``schema/<group>/<name>``, the
    plug-ins' ``planner/<name>``, ``schema/run``. Called by :func:`compose` and before each Hydra
    app (``ink.run``, ``ink.train``) composes, not on import: loading the planner plug-ins imports
    modules that import this one."""
    global _REGISTERED
    cs = ConfigStore.instance()
    # a launcher's job may find the ConfigStore reset to its parent's (Hydra restores the singletons
    # in each job of a joblib or Ray worker): then store again
    if _REGISTERED and "run.yaml" in cs.repo.get("schema", {}):
        return
    _REGISTERED = True
    if not OmegaConf.has_resolver("ink.pid"):  # run and sweep directories: runs started in the same second differ
        OmegaConf.register_new_resolver("ink.pid", lambda: str(os.getpid()))
    if not OmegaConf.has_resolver("ink.options"):  # --help lists each config group's real options
        OmegaConf.register_new_resolver("ink.options", group_options)
    from ink.plugins import registry

    for group in GROUPS:
        for name, node in schemas(group).items():
            cs.store(group=f"schema/{group}", name=name, node=node)
        for name, found in registry(group).items():
            if not (CONF_DIR / group / f"{name}.yaml").is_file():  # a plug-in: its schema's defaults are its values
                store_option(group, name, found.plugin.schema)
    cs.store(group="schema", name="run", node=RunConfig)
    cs.store(group="schema", name="train", node=TrainRunConfig)


def store_option(group: str, name: str, schema: type) -> None:
    """``GROUP=NAME`` (a plug-in's option) as Hydra's ConfigStore option ``GROUP/NAME``: the schema
    with its defaults."""
    ConfigStore.instance().store(group=group, name=name,
                                 node=OmegaConf.merge(OmegaConf.structured(schema), {"name": name}))


def register_paths(overrides: Sequence[str]) -> None:
    """Make each ``planner=module:Class`` of ``overrides`` (a sweep's values too) a ConfigStore option,
    so Hydra composes it like a registered plug-in (:mod:`ink.plugins`'s quick path)."""
    from ink.plugins import claimed, find, is_path

    for o in overrides:
        key, _, value = o.lstrip("+").partition("=")
        if key in ("planner", "env", "lowlevel"):
            for name in value.split(","):
                claimed(key, name.strip())  # a name two distributions register: refused, naming both
        if key == "planner":
            for name in value.replace("\\", "").split(","):  # a sweep's values come escaped (my_module\:Class)
                if is_path(name.strip()):
                    store_option("planner", name.strip(), find(name.strip()).plugin.schema)


@dataclass
class TrainConfig:
    """``python -m ink.train``'s options (``train.*``); their defaults live here, once."""

    env: str = "pointenv"
    total_steps: int = 30_000
    seed: int = 0
    arena: int = 8  # obstacle-free arena side, in maze cells
    min_goal: float = 0.3  # goal distance range, in maze cells
    max_goal_start: float = 0.6
    max_goal_end: float = 2.5
    curriculum_fraction: float = 0.6  # of training over which the maximum grows
    goal_radius: float = 0.25  # success radius, in maze cells
    episode_steps: int = 40
    net: tuple[int, ...] = (64, 64)
    learning_rate: float = 1e-3
    batch_size: int = 256
    gamma: float = 0.95
    learning_starts: int = 1000
    eval_every: int = 2_000
    eval_episodes: int = 50  # goals per periodic evaluation (success at 1 cell)
    final_eval_episodes: int = 200  # goals per distance in the final evaluation (0.5 / 1 / 1.5 cells)
    checkpoint_every: int = 5_000
    resize: int = 2  # pointenv only
    noise: float = 0.1  # pointenv only
    substeps: int = 10  # pointenv only (env.substeps)
    arena_walls: int = 0  # wall cells placed at random in the arena (teaches surviving contact)
    algo: str = "sac"  # "sac", or "ppo" (vectorised envs; better throughput for the ant)
    n_envs: int = 8  # ppo only
    ppo_steps: int = 256  # ppo rollout length per env
    train_freq: int = 1  # sac only: env steps between updates ...
    gradient_steps: int = 1  # ... and gradient steps per update
    obs_frame: str = "world"  # "heading": target and velocity in the ant's heading frame (ink.lowlevel.policy)
    shaping: float = 0.0  # weight of the progress reward (cells gained toward the goal); 0 = sparse
    fall_penalty: float = 0.0  # reward on falling (ant only), which ends the episode
    min_up: float = 0.0  # ant falls when its torso's up axis has a z below this ...
    max_height: float = float("inf")  # ... or its torso rises above this (a jump), besides flipping
    ctrl_cost: float = 0.0  # weight of the squared action norm, subtracted each step
    renew_goals: bool = False  # a reached goal gives way to a new one in the same episode (no terminal state),
    #                            so that goals reached sooner leave time for more: what pays for pace in the mazes
    chase: float = 0.0  # chance an episode's goal runs max_goal_end cells ahead of the body along a direction,
    #                     never reached: the progress reward is then the pace (OGBench's directional expert task)
    step_cost: float = 0.0  # subtracted every step until the goal: the progress reward sums to the distance
    #                         however slowly it is covered, so this is what pays for pace (OGBench's time limits)
    action_scale: float = 1.0  # the env receives this times the policy's action (in [-1, 1]): a weaker ant
    #                            (gear 150 at 1) cannot jump or throw itself over; the checkpoint keeps it for use
    turn_goals: float = 0.0  # ant only: chance a goal is drawn behind the ant (within 60 degrees of its
    #                          back): the InK loop often sends it back the way it came
    normalize: bool = False  # running observation/return normalisation (SB3 VecNormalize)
    goal_switch: float = 0.0  # per-step chance of a new goal mid-episode (the InK loop replans often)
    continue_episodes: float = 0.0  # chance a new episode keeps the body as it is (not fallen): the
    #                                 InK loop runs one body for thousands of steps, not 200 from a fresh pose
    wall_goals: float = 0.0  # chance an episode first aims at a wall cell's centre; contact then switches
    #                          the goal to a free one, as a bump does in the InK loop (needs arena_walls)
    log_std_init: float = 0.0  # ppo only: initial log std of the Gaussian actions (lower = calmer exploration)
    arena_layouts: tuple[str, ...] = ()  # maze arenas: shipped layouts (or files) that replace the square
    #                                      arena; vectorised env i trains in layout i mod n (corridors, turns, contact)
    init_from: str = ""  # ppo only: start the actor (and observation statistics) from this weights-only
    #                      checkpoint (a name in ink/lowlevel/checkpoints or a path); the critic starts fresh
    task: str = "reach"  # "reach": goals (the walking policy); "right" (antmaze): get back on its feet from a
    #                      tipping state of right_starts (the ant's righting policy, lowlevel.righting)
    right_starts: str = ""  # task=right: the tipping states (python -m ink.lowlevel.tipping --out FILE.npz);
    #                         one in ten is held out for the success curve
    right_hold: int = 20  # task=right: steps upright in a row (up-z >= 0.8, height >= 0.4) that count as standing
    maze_eval_seeds: int = 0  # antmaze: at every checkpoint, run `python -m ink.bench antmaze` on the snapshot
    #                           (every U class, both directions, this many seeds each, from seed 500000); the
    #                           result is then the snapshot that reached most goals there (then fewest flips, fewest samples)

    def __post_init__(self) -> None:
        _check(self.algo in ("sac", "ppo"), "train.algo", f"use sac or ppo, got {self.algo!r}")
        _check(self.task in ("reach", "right"), "train.task", f"use reach or right, got {self.task!r}")
        _check(self.right_hold >= 1, "train.right_hold", f"must be >= 1 step, got {self.right_hold}")
        _check(self.obs_frame in ("world", "heading"), "train.obs_frame", f"use world or heading, got {self.obs_frame!r}")
        _check(self.total_steps >= 1, "train.total_steps", f"must be >= 1, got {self.total_steps}")
        _check(0 < self.min_goal <= self.max_goal_end, "train.min_goal", "need 0 < min_goal <= max_goal_end")
        _check(self.episode_steps >= 1 and self.n_envs >= 1, "train.episode_steps", "episode_steps and n_envs must be >= 1")
        _check(0 <= self.chase <= 1, "train.chase", f"must be a chance in [0, 1], got {self.chase}")
        _check(self.step_cost >= 0, "train.step_cost", f"must be >= 0 (a cost per step), got {self.step_cost}")
        _check(0 < self.action_scale <= 1, "train.action_scale", f"must be in (0, 1], got {self.action_scale}")
        _check(self.arena >= 1 and 0 <= self.arena_walls < self.arena ** 2, "train.arena_walls",
               f"need arena >= 1 and 0 <= arena_walls < arena^2, got {self.arena} / {self.arena_walls}")


@dataclass
class TrainRunConfig:
    """``python -m ink.train``: the env group, the training options (their defaults live in
    :class:`ink.lowlevel.train.TrainConfig`), where results go."""

    env: Any = MISSING
    lowlevel: Any = MISSING
    train: TrainConfig = MISSING
    name: str = MISSING
    resume: bool = MISSING
    install: bool = MISSING
    logs_dir: str = MISSING


def planner_conf(name: str, **changes: Any) -> Any:
    """``planner=NAME``'s schema object with ``conf/planner/NAME.yaml``'s values (the one place they
    live; composed by Hydra as a run composes them) and ``changes`` applied, every value checked:
    how code outside a run (tests, notebooks, ``ink.planners.make_planner``) gets a planner's settings."""
    from ink.plugins import PluginError, is_path

    if is_path(name):
        try:
            register_paths([f"planner={name}"])
        except PluginError as exc:
            raise ConfigError(str(exc)) from None
    elif name not in schemas("planner"):
        raise ConfigError(f"planner: unknown planner {name!r}; choose one of {', '.join(sorted(schemas('planner')))}")
    try:
        merged = OmegaConf.merge(_composed_planner(name), changes)
    except Exception as exc:  # an unknown key or a wrong type in changes
        raise ConfigError(f"planner={name}: {str(exc).splitlines()[0]}") from None
    return validate(merged)


@functools.cache
def _composed_planner(name: str) -> DictConfig:
    """The ``planner`` node of ``python -m ink.run planner=NAME``'s config (composed once a name:
    a merge leaves it as it is)."""
    return compose([f"planner={name}"]).planner


def compose(overrides: Sequence[str] = (), config_name: str = "config") -> DictConfig:
    """The config ``python -m ink.run OVERRIDES...`` would run with (Hydra's compose API over ``conf/``)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    register()
    register_paths(overrides)
    if GlobalHydra.instance().is_initialized():  # e.g. inside a Hydra app: compose beside it
        return hydra_compose(config_name, overrides=list(overrides))
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        return hydra_compose(config_name, overrides=list(overrides))


def validate(cfg: DictConfig) -> Any:
    """The typed config objects (a :class:`RunConfig`, or what ``cfg`` is a schema of), with every
    value check run; raises :class:`ConfigError` naming the key."""
    from omegaconf.errors import OmegaConfBaseException

    unknown = unknown_keys(cfg)
    if unknown:
        raise ConfigError(unknown_key(*unknown[0]))
    from omegaconf.errors import MissingMandatoryValue

    try:
        out = OmegaConf.to_object(cfg)
    except MissingMandatoryValue as exc:  # a ??? value, e.g. lowlevel=sb3's path
        key = exc.full_key or str(exc).split(": ")[-1]
        raise ConfigError(f"{key}: no value given and it has no default; set it, e.g. {key}=VALUE") from None
    except OmegaConfBaseException as exc:  # e.g. a value missing from a user's own YAML
        raise ConfigError(str(exc).splitlines()[0]) from None
    planner = getattr(out, "planner", out)
    if hasattr(planner, "subgoals") and hasattr(planner, "clearance"):  # InK's options, a plug-in's schema too
        _subgoal_rule(str(planner.subgoals), _number(planner.clearance, "planner.clearance"))
    return out


def _number(value: Any, key: str) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{key}: expected a number, got {value!r}") from None


def field_names(schema: Any) -> list[str] | None:
    """A schema dataclass's fields, in order (None for what is not one)."""
    import dataclasses

    return [f.name for f in dataclasses.fields(schema)] if dataclasses.is_dataclass(schema) else None


def unknown_key(key: str, what: str, fields: Sequence[str] | None) -> str:
    """The one line for a key no schema has (``+KEY=VALUE`` or a misspelt ``KEY=VALUE``)."""
    return (f"{key}: not an option of {what}" + (f" (its options: {', '.join(fields)})" if fields else "")
            + "; check the spelling (`--help` lists every key)")


def unknown_keys(node: Any, prefix: str = "") -> list[tuple[str, str, list[str]]]:
    """Keys a schema does not have that ``+KEY=VALUE`` added to a structured config (Hydra lets
    ``+`` append to any node; ``OmegaConf.to_object`` would drop them without a word): each as
    (dotted key, what it is not an option of, that schema's fields)."""
    if not isinstance(node, DictConfig):
        return []
    out = []
    schema = OmegaConf.get_type(node)
    fields = field_names(schema)
    for key in node.keys():
        if fields is not None and key not in fields:
            name = node.get("name") if "name" in fields else None
            what = f"{prefix.rstrip('.')}={name}" if name and prefix else (prefix.rstrip(".") or "the run")
            out.append((f"{prefix}{key}", f"{what} ({schema.__name__})", fields))
        elif OmegaConf.is_dict(node._get_node(key)):
            out += unknown_keys(node._get_node(key), f"{prefix}{key}.")
    return out



__all__ = ["ConfigError", "RunConfig", "TrainConfig", "TrainRunConfig", "compose", "planner_conf", "register", "validate"]
