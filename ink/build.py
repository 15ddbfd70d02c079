"""The one factory: from one resolved config, the env, planner, low level, knowledge map and seeds.

``python -m ink.run``, both benchmarks, ``python -m ink.train`` and replay build through here, so a
run means the same thing everywhere. Benchmarks get their configs with :func:`compose` (Hydra's
compose API over ``conf/``): a bench option is a Hydra override, and :func:`command` is the
``python -m ink.run ...`` line that re-runs one of its runs.

Seeds: a run has one ``seed``; :class:`Seeds` derives the env-noise, low-level, planner and
random-goal seeds from it with numpy's ``SeedSequence`` (independent streams), the same way
wherever the run is built.

About 420 lines, as the one place where each component is assembled from its config (and the
checks before Hydra runs: :func:`config_error`, :func:`parse_overrides`).
"""

from __future__ import annotations

import shlex
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
from hydra.errors import HydraException
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from ink import config as C
from ink.core.belief import named_belief, world_from_spec
from ink.core.grid import Cell, GridMap
from ink.envs.layouts import Layout, LayoutError, load_layout
from ink.loop.agent import Agent, Emit, LowLevel, discard
from ink.planners import Planner, make_planner
from ink.planners.exact import BudgetExceeded

CONF_DIR = C.CONF_DIR
MAZE_ENVS = ("pointenv", "pointmaze", "antmaze")
#: the errors a user can fix (a value, a file, a world, a checkpoint; Hydra's composition errors):
#: one or two lines, exit 2
#: (a search that exceeds its documented node or seconds budget is one too: raise it or use less)
USER_ERRORS: tuple[type[Exception], ...] = (C.ConfigError, LayoutError, HydraException, OmegaConfBaseException,
                                            BudgetExceeded)


def user_error(exc: Exception) -> str:
    """A user error in one line (Hydra's multi-line messages folded, its cause appended)."""
    text = str(exc).split("Config search path")[0]
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    msg = lines[0] if lines else type(exc).__name__
    if len(lines) > 1 and lines[1].startswith("Available options"):
        msg += f" {lines[1]} {', '.join(lines[2:])}"
    elif len(lines) > 1 and isinstance(exc, (HydraException, OmegaConfBaseException)):
        msg += f" {lines[1]}"
    if exc.__cause__ is not None:  # e.g. "Error merging override x=abc" <- "Value 'abc' ... Float"
        msg += f": {str(exc.__cause__).splitlines()[0]}"
    return msg


@dataclass(frozen=True)
class Seeds:
    run: int
    env: int  # env noise (the point env), MuJoCo's initial state
    lowlevel: int  # stochastic policies
    planner: int  # BWTS, BAMCP
    goals: int  # random goals after the first

    @property
    def recovery(self) -> int:
        """The ant's unsticking (its wander points): the low level's seed + 1."""
        return self.lowlevel + 1

    @classmethod
    def of(cls, seed: int) -> "Seeds":
        env, lowlevel, planner, goals = (int(s.generate_state(1)[0]) for s in np.random.SeedSequence(seed).spawn(4))
        return cls(int(seed), env, lowlevel, planner, goals)


@dataclass
class Run:
    """Everything one run needs; :meth:`agent` makes the InK loop over it."""

    config: C.RunConfig
    env: Any
    planner: Planner | None  # None for planner=sorb (its own loop, ink.loop.sorb)
    lowlevel: LowLevel
    start: Cell  # knowledge cells
    goal: Cell
    goals: list[Cell]  # the goal sequence: ``goal``, then ``config.goals - 1`` random free cells
    seeds: Seeds
    checkpoint: Path | None = None  # the low level's weights, if it has any

    def agent(self, emit: Emit = discard) -> Any:
        """The InK loop (:class:`ink.loop.agent.Agent`), or SoRB's own (:class:`ink.loop.sorb.SorbAgent`)."""
        if self.config.planner.name == "sorb":
            from ink.loop.sorb import SorbAgent

            return SorbAgent(self.env, self.lowlevel, self.checkpoint, planner_options(self.config.planner),
                             self.seeds.planner, emit, self.config.step_cap)
        return Agent(self.env, self.planner, self.lowlevel, GridMap.unknown(self.env.grid_shape), emit,
                     self.config.step_cap)


def compose(overrides: Sequence[str] = (), config_name: str = "config") -> DictConfig:
    """The config ``python -m ink.run OVERRIDES...`` would run with (Hydra's compose API over ``conf/``)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    if GlobalHydra.instance().is_initialized():  # e.g. inside a Hydra app: compose beside it
        return hydra_compose(config_name, overrides=list(overrides))
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        return hydra_compose(config_name, overrides=list(overrides))


def config_error(args: list[str], config_name: str = "config") -> str | None:
    """Hydra's own verdict on a run's overrides (a wrong type, an unknown key or option), in one
    line, or None when they compose. A sweep (``-m``) is checked value by value: each value of each
    swept key with the others at their first. Other Hydra flags are left to Hydra."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    flags = [a for a in args if a.startswith("-")]
    if set(flags) - {"-m", "--multirun"}:
        return None
    overrides = [a for a in args if not a.startswith("-")]
    try:
        parsed = OverridesParser.create().parse_overrides(overrides)
    except USER_ERRORS as exc:
        return user_error(exc)
    if not flags:
        candidates = [overrides]
    else:  # the sweep's values, one key at a time
        first = [o.input_line if not o.is_sweep_override() else f"{o.get_key_element()}={next(iter(o.sweep_string_iterator()))}"
                 for o in parsed]
        candidates = [first]
        for i, o in enumerate(parsed):
            if o.is_sweep_override():
                candidates += [first[:i] + [f"{o.get_key_element()}={v}"] + first[i + 1:] for v in o.sweep_string_iterator()]
    for candidate in candidates:
        try:
            cfg = compose([c for c in candidate if not c.lstrip("+~").startswith(("hydra/", "hydra."))], config_name)
            if config_name == "config":
                C.validate(cfg)  # the values too (logs_dir, trace_name, ...), before Hydra makes a run directory
        except USER_ERRORS as exc:
            return user_error(exc)
    return None


def planner_names() -> set[str]:
    """The ``planner=`` choices of ``conf/planner/`` (the cell planners and SoRB's own loop)."""
    return {p.stem for p in (CONF_DIR / "planner").glob("*.yaml")}


def parse_overrides(items: list[str], planners: list[str]) -> dict[str, list[str]]:
    """``--set`` items as Hydra overrides per planner: ``bwts.iterations=2000`` is
    ``planner.iterations=2000`` for BWTS's runs; any other ``KEY=VALUE`` applies to every run."""
    out: dict[str, list[str]] = {p: [] for p in planners}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise C.ConfigError(f"--set {item!r}: expected PLANNER.KEY=VALUE (e.g. bwts.iterations=2000) or KEY=VALUE")
        head, dot, rest = key.partition(".")
        if dot and head in planner_names():
            if head in out:
                out[head].append(f"planner.{rest}={value}")
        else:
            for p in out:
                out[p].append(item)
    return out


def command(overrides: Sequence[str]) -> str:
    """The shell command that runs these overrides."""
    return " ".join(["python", "-m", "ink.run", *(shlex.quote(o) for o in overrides)])


def build(cfg: DictConfig | C.RunConfig, layout: Layout | None = None) -> Run:
    """A run from a composed config, or from a resolved one without schemas (a trace's), validated
    here (a bad value raises :class:`ConfigError`); ``layout`` replaces the world the config names
    (replay: the world recorded in a trace)."""
    rc = cfg if isinstance(cfg, C.RunConfig) else C.validate(cfg)
    if not isinstance(rc, C.RunConfig):
        rc = typed_config(cfg)
    seeds = Seeds.of(rc.seed)
    if rc.env.name == "grid":
        env, start, goal = build_grid(rc.env, layout)
        from ink.lowlevel.discrete import DiscreteMove

        lowlevel: Any = DiscreteMove()
        checkpoint = None
    elif rc.env.name in MAZE_ENVS:
        env, start, goal = build_maze(rc.env, layout)
        lowlevel, checkpoint = build_lowlevel(rc.lowlevel, rc.env, env, seeds)
    else:
        raise C.ConfigError(f"env.name: {rc.env.name!r} is not an env; use env=grid, pointenv, pointmaze or antmaze")
    if rc.planner.name == "sorb":
        check_sorb(rc, checkpoint)
        planner: Any = None  # SoRB plans over states, not cells: Run.agent builds its own loop
    else:
        planner = build_planner(rc.planner, rc.env.name, env.grid_shape, start, goal, seeds.planner)
    return Run(rc, env, planner, lowlevel, start, goal, goal_sequence(env, start, goal, rc.goals, seeds.goals), seeds,
               checkpoint)


def check_sorb(rc: C.RunConfig, checkpoint: Path | None) -> None:
    """SoRB needs a point env and a SAC low level that shipped its critic."""
    if rc.env.name not in ("pointenv", "pointmaze") or checkpoint is None:
        raise C.ConfigError(f"planner=sorb runs on the point envs with a trained SAC low level (lowlevel=policy); "
                            f"got env={rc.env.name}, lowlevel={rc.lowlevel.name}")
    from ink.lowlevel.critic import Critic

    try:
        Critic(checkpoint)
    except ValueError as exc:
        raise C.ConfigError(f"planner=sorb: {exc}") from None


def grid_walls(ec: C.GridEnvConf) -> Layout:
    """The grid env's true world: ``env.map_file`` (the layout format of the mazes) or a world spec."""
    if ec.map_file:
        return load_layout(ec.map_file)
    try:
        return Layout(ec.world, world_from_spec(ec.world, (int(ec.shape[0]), int(ec.shape[1]))))
    except ValueError as exc:
        raise C.ConfigError(f"env.world: {exc}") from None


def build_grid(ec: C.GridEnvConf, layout: Layout | None = None) -> tuple[Any, Cell, Cell]:
    from ink.envs.gridworld import GridEnv

    layout = layout or grid_walls(ec)
    start, goal = _cell(ec.start), _cell(ec.goal)
    layout.check(start, goal)
    return GridEnv(layout.walls, start, goal), start, goal


def build_maze(ec: C.MazeEnvConf, layout: Layout | None = None) -> tuple[Any, Cell, Cell]:
    """A continuous maze env and its start and goal knowledge cells (``env.start`` / ``env.goal``
    are maze cells; null = the first / last free cell)."""
    layout = layout or load_layout(ec.layout)
    if ec.name == "pointenv":
        from ink.envs.pointenv import PointEnv

        env: Any = PointEnv(layout, ec.resize, ec.noise, ec.substeps, resolution=ec.resolution)
    else:
        from ink.envs.mujoco import MAZES

        env = MAZES[ec.name](layout, resolution=ec.resolution)
    free = layout.free_cells()
    start = _cell(ec.start) if ec.start is not None else free[0]
    goal = _cell(ec.goal) if ec.goal is not None else free[-1]
    layout.check(start, goal)
    r = int(ec.resolution)
    return env, (start[0] * r, start[1] * r), (goal[0] * r, goal[1] * r)


def build_lowlevel(lc: Any, ec: C.MazeEnvConf, env: Any, seeds: Seeds) -> tuple[LowLevel, Path | None]:
    """The monitored executor with the configured controller (scripted, policy, or the ant's) and
    the checkpoint it acts with (None for the scripted controller)."""
    from ink.lowlevel.continuous import MonitoredExecutor, ScriptedController

    if lc.name == "scripted":
        if ec.name == "antmaze" or ec.scripted is None:
            raise C.ConfigError(f"lowlevel=scripted drives the point envs only; env={ec.name} needs "
                                "lowlevel=policy (or the ant's lowlevel=ant)")
        gain = lc.gain if lc.gain is not None else ec.scripted.gain
        damping = lc.damping if lc.damping is not None else ec.scripted.damping
        controller: Any = ScriptedController(gain, damping, env.velocity)
        checkpoint = None
    else:
        from ink.lowlevel.policy import PolicyController, set_threads

        if lc.name == "ant" and ec.name != "antmaze":
            raise C.ConfigError(f"lowlevel=ant is the ant's (env=antmaze); env={ec.name} takes lowlevel=policy "
                                "or lowlevel=scripted")
        set_threads(lc.threads)
        try:
            controller = PolicyController(lc.checkpoint or ec.name, carrot=lc.carrot, stochastic=lc.stochastic,
                                          seed=seeds.lowlevel)
        except (FileNotFoundError, ValueError) as exc:
            raise C.ConfigError(f"lowlevel.checkpoint: {exc}") from None
        trained_on = controller.meta.get("env")
        if trained_on is not None and trained_on != ec.name:
            raise C.ConfigError(f"lowlevel.checkpoint: {controller.path.name} was trained on env={trained_on} "
                                f"(observations of {controller.net.n_in} values); this run is env={ec.name}: "
                                f"use a checkpoint trained on {ec.name} (the default: lowlevel.checkpoint=null)")
        checkpoint = controller.path
        if lc.name == "ant":
            from ink.lowlevel.ant import AntController

            controller = AntController(controller, env.abstraction, lc, seeds.recovery)
    return MonitoredExecutor(controller, lc.radius, ec.executor.stall_steps, ec.executor.budget), checkpoint


def planner_options(pc: Any) -> dict[str, Any]:
    """The constructor options of a planner schema object (without its name)."""
    options = asdict(pc)
    options.pop("name")
    return options


def build_planner(pc: Any, env_name: str, shape: tuple[int, int], start: Cell, goal: Cell, seed: int) -> Planner:
    """A planner from its schema object; a named prior (``planner.belief``) becomes the belief set on
    the knowledge grid's shape, refused clearly when its grid differs. On a maze a line-wall prior
    (h, v, hv) is none of the maze's worlds: BWTS then restarts from it at every new wall."""
    options = planner_options(pc)
    if env_name != "grid" and pc.name == "bwts" and options.get("belief") in ("h", "v", "hv"):
        # a maze is none of W_hv's worlds: the family models the next wall, and BWTS restarts from it
        options["restart_prior"] = options.pop("belief")
    if options.get("belief") is not None:
        name = str(options["belief"])
        try:
            belief = named_belief(name, shape, start, goal)
        except ValueError as exc:
            raise C.ConfigError(f"planner.belief: {exc}") from None
        if belief.shape != tuple(shape):
            hint = " (e.g. env.layout=four_rooms@12 with planner.belief=w3)" if env_name != "grid" else ""
            raise C.ConfigError(f"planner.belief={name}: its worlds are {belief.shape[1]}x{belief.shape[0]} cells but "
                                f"the knowledge map of env={env_name} is {shape[1]}x{shape[0]}; use a maze on the prior's "
                                f"grid{hint}")
        try:
            belief.check_solvable(start, goal)
        except ValueError as exc:
            raise C.ConfigError(f"planner.belief={name}: {exc}") from None
        options["belief"] = belief
    if pc.name in ("bwts", "bamcp", "exact"):
        options["seed"] = seed
    if pc.name == "exact":
        options["progress"] = search_progress("exact search", pc.node_budget)
    return make_planner(pc.name, **options)


def search_progress(desc: str, budget: int) -> Callable[[int, int], None]:
    """A progress bar of a long search's nodes against its budget, on stderr, shown only once the
    search has gone on for 5 seconds (a search that ends sooner prints nothing)."""
    bar = None

    def update(nodes: int, _entries: int) -> None:
        nonlocal bar
        if bar is None:
            from tqdm import tqdm

            bar = tqdm(total=budget, desc=desc, unit="node", delay=5, leave=False, mininterval=1.0)
        bar.update(nodes - bar.n)

    return update


def goal_sequence(env: Any, start: Cell, goal: Cell, n: int, seed: int) -> list[Cell]:
    """The first goal, then ``n - 1`` random free knowledge cells that the start can reach (a maze
    with a walled-off pocket never draws a goal in it)."""
    from ink.core.search import UNREACHABLE, distance_field

    goals = [goal]
    if n > 1:
        reach = distance_field(true_walls(env), start) < UNREACHABLE
        free = [c for c in free_cells(env) if reach[c[1], c[0]]]
        rng = np.random.default_rng(seed)
        goals += [free[rng.integers(len(free))] for _ in range(n - 1)]
    return goals


def true_walls(env: Any) -> np.ndarray:
    """The env's true walls in knowledge cells (the grid's, or the maze's refined)."""
    return env.abstraction.refine(env.layout.walls) if hasattr(env, "abstraction") else env.walls


def free_cells(env: Any) -> list[Cell]:
    """The env's free knowledge-map cells ``(x, y)``, row by row."""
    return [(int(x), int(y)) for y, x in np.argwhere(~true_walls(env))]


def train_config(cfg: DictConfig) -> C.TrainConfig:
    """``python -m ink.train``'s options, validated, with the env's own settings filled in."""
    tc = C.validate(cfg)
    options = asdict(tc.train)
    options["env"] = tc.env.name
    if tc.env.name == "pointenv":
        options.update(resize=tc.env.resize, noise=tc.env.noise)
    if tc.env.name not in MAZE_ENVS:
        raise C.ConfigError(f"env={tc.env.name}: low levels are trained for the continuous envs {MAZE_ENVS}")
    if options["maze_eval_seeds"] and tc.env.name != "antmaze":
        raise C.ConfigError("train.maze_eval_seeds: the maze evaluation is the ant's (env=antmaze); use 0 for other envs")
    options["net"] = tuple(options["net"])
    options["arena_layouts"] = tuple(options["arena_layouts"])
    return C.TrainConfig(**options)


def group_defaults(cfg: DictConfig) -> DictConfig:
    """The config ``conf/`` composes for a (recorded) config's group options, with its schemas."""
    return compose([f"planner={cfg.planner.name}", f"env={cfg.env.name}", f"lowlevel={cfg.lowlevel.name}"])


def known_config(cfg: DictConfig) -> tuple[DictConfig, list[str]]:
    """A recorded config (a trace's) without the keys this InK's schemas no longer have, and those
    keys (dotted): an option that was removed since the run was recorded is dropped, not fatal
    (replay says which it dropped; a run that depended on it will not reproduce identically)."""
    try:
        base = group_defaults(cfg)
    except (HydraException, OmegaConfBaseException):
        return cfg, []  # a group option that is gone: typed_config says so
    known = OmegaConf.to_container(base, resolve=False)
    recorded = OmegaConf.to_container(cfg, resolve=False)
    dropped: list[str] = []

    def prune(node: dict, ref: dict, prefix: str) -> None:
        for k in list(node):
            if k not in ref:
                dropped.append(prefix + str(k))
                del node[k]
            elif isinstance(node[k], dict) and isinstance(ref[k], dict):
                prune(node[k], ref[k], f"{prefix}{k}.")

    prune(recorded, known, "")
    return (OmegaConf.create(recorded) if dropped else cfg), dropped


def typed_config(cfg: DictConfig) -> C.RunConfig:
    """A resolved config (e.g. the one a trace carries) checked against the schemas of its groups."""
    try:
        return C.validate(OmegaConf.merge(group_defaults(cfg), cfg))
    except (HydraException, OmegaConfBaseException) as exc:
        raise C.ConfigError(f"the recorded config does not fit this InK's schemas: {user_error(exc)}") from None


def _cell(value: Sequence[int]) -> Cell:
    return (int(value[0]), int(value[1]))
