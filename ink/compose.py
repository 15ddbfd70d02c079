"""Configs as Hydra composes them: the composed config of ``python -m ink.run OVERRIDES...``
(:func:`compose`), Hydra's verdict on a command line before anything runs (:func:`config_error`),
user errors in one line, bench options as overrides (:func:`parse_overrides`, :func:`command`), and
a recorded config (a trace's) fitted to this InK's schemas (:func:`known_config`, :func:`typed_config`).

The factory that builds a run from a composed config is :mod:`ink.build`.
"""

from __future__ import annotations

import copy
import functools
import shlex
from dataclasses import asdict
from pathlib import Path
from typing import Any, Sequence

from hydra.errors import HydraException
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from ink import config as C
from ink.envs.layouts import LayoutError
from ink.planners.exact import BudgetExceeded
from ink.plugins import PluginError

CONF_DIR = C.CONF_DIR
compose = C.compose  # the composed config of `python -m ink.run OVERRIDES...` (it lives beside the schemas)
MAZE_ENVS = ("pointenv", "pointmaze", "antmaze", "ogbench")
#: the errors a user can fix (a value, a file, a world, a checkpoint; Hydra's composition errors):
#: one or two lines, exit 2
#: (a search that exceeds its documented node or seconds budget is one too: raise it or use less)
USER_ERRORS: tuple[type[Exception], ...] = (C.ConfigError, LayoutError, HydraException, OmegaConfBaseException,
                                            BudgetExceeded, PluginError)


def user_error(exc: Exception) -> str:
    """A user error in one line (Hydra's multi-line messages folded, its cause appended)."""
    import re

    text = str(exc).split("Config search path")[0]
    cause = str(exc.__cause__).splitlines()[0] if exc.__cause__ is not None else ""
    hydra_unknown = re.match(r"Could not override '([^']+)'\. To append to your config use \+\S+ ?Key '[^']+' not in '([^']+)'",
                             " ".join((text.replace("\n", " ").strip(), cause)))
    if hydra_unknown:  # Hydra suggests the '+', which would add a key nothing reads
        key, schema = hydra_unknown.groups()
        return C.unknown_key(key, schema, C.field_names(C.schema_named(schema)))
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    msg = lines[0] if lines else type(exc).__name__
    if len(lines) > 1 and lines[1].startswith("Available options"):
        msg += f" {lines[1]} {', '.join(lines[2:])}"
    elif len(lines) > 1 and isinstance(exc, (HydraException, OmegaConfBaseException)):
        msg += f" {lines[1]}"
    if exc.__cause__ is not None:  # e.g. "Error merging override x=abc" <- "Value 'abc' ... Float"
        msg += f": {str(exc.__cause__).splitlines()[0]}"
    return msg


#: Hydra's flags that take a value (``--config-dir DIR`` or ``--config-dir=DIR``)
VALUE_FLAGS = ("--config-dir", "-cd", "--config-path", "-cp", "--config-name", "-cn", "--experimental-rerun")


def split_args(args: Sequence[str]) -> tuple[list[str], list[str]]:
    """A command line's Hydra flags (each with its value) and its overrides."""
    flags: list[str] = []
    overrides: list[str] = []
    it = iter(args)
    for a in it:
        if a in VALUE_FLAGS:
            flags += [a, next(it, "")]
        elif a.startswith("-"):
            flags.append(a)
        else:
            overrides.append(a)
    return flags, overrides


def search_path(args: Sequence[str]) -> list[str]:
    """The ``hydra.searchpath=[...]`` override that a command line's ``--config-dir DIR`` (``-cd``)
    and its own ``hydra.searchpath`` give, for composing as Hydra will (empty when neither is there):
    a user's config directory with planners, envs or whole experiments of their own."""
    flags, overrides = split_args(args)
    dirs = [flags[i + 1] for i, f in enumerate(flags) if f in ("--config-dir", "-cd")]
    dirs += [f.split("=", 1)[1] for f in flags if f.startswith(("--config-dir=", "-cd="))]
    entries = [f"file://{Path(d).absolute()}" for d in dirs]
    for o in overrides:
        if o.startswith("hydra.searchpath="):
            value = o.split("=", 1)[1].strip("[]")
            entries += [e.strip().strip("'\"") for e in value.split(",") if e.strip()]
    return [f"hydra.searchpath=[{','.join(override_value(e) for e in entries)}]"] if entries else []


def config_error(args: list[str], config_name: str = "config") -> str | None:
    """Hydra's own verdict on a run's overrides (a wrong type, an unknown key or option), in one
    line, or None when they compose, with the search path a ``--config-dir`` or ``hydra.searchpath``
    gives. A sweep (``-m``) is checked value by value: each value of each swept key with the others
    at their first. Other Hydra flags are left to Hydra."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    flags, overrides = split_args(args)
    names = {f.split("=", 1)[0] for f in flags if f.startswith("-")}
    if names - {"-m", "--multirun", "--config-dir", "-cd"}:
        return None
    extra = search_path(args)
    overrides = [o for o in overrides if not o.startswith("hydra.searchpath=")]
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
            cfg = compose([c for c in candidate if not c.lstrip("+~").startswith(("hydra/", "hydra."))] + extra, config_name)
            if config_name == "config":
                C.validate(cfg)  # the values too (logs_dir, trace_name, ...), before Hydra makes a run directory
            elif config_name == "train":
                train_config(cfg)  # the training's own checks (its name, the env, ...), before Hydra's directory
        except USER_ERRORS as exc:
            return user_error(exc)
    return None


#: Hydra's launcher plugins and the extra of pyproject.toml that installs each
LAUNCHER_EXTRAS = {"joblib": "sweeps", "ray": "ray", "submitit_slurm": "slurm", "submitit_local": "slurm"}
SWEEP_FLAGS = ("-m", "--multirun")


def flags_first(args: list[str]) -> list[str]:
    """Hydra's flags (``-m``, ``--config-dir DIR``, ...) moved before the overrides, where Hydra's
    parser wants them (``python -m ink.run planner=dstar,bwts -m`` is the same sweep as
    ``-m planner=dstar,bwts``)."""
    flags, overrides = split_args(args)
    return flags + overrides


def _hydra_composed(overrides: Sequence[str]) -> DictConfig:
    """The config with its ``hydra`` node, as ``python -m ink.run OVERRIDES`` composes it (hydra/
    overrides included)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    C.register()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base=None):
        return hydra_compose("config", overrides=list(overrides), return_hydra_config=True)


def launcher_error(overrides: Sequence[str]) -> str | None:
    """A sweep's ``hydra/launcher=`` and ``hydra.launcher.*`` overrides checked before Hydra runs:
    a launcher whose plugin is not installed names the extra that installs it."""
    wanted = [o.split("=", 1)[1] for o in overrides if o.lstrip("+").startswith("hydra/launcher=")]
    try:
        _hydra_composed([o for o in overrides if o.lstrip("+~").startswith(("hydra/", "hydra."))])
    except USER_ERRORS as exc:
        name = wanted[-1] if wanted else ""
        if name in LAUNCHER_EXTRAS and f"hydra/launcher/{name}" in str(exc):
            return (f"hydra/launcher={name}: that launcher's Hydra plugin is not installed; install it with "
                    f"pip install -e \".[{LAUNCHER_EXTRAS[name]}]\"")
        return user_error(exc)
    return None


def pinned_sweep_dir(overrides: Sequence[str]) -> str:
    """The sweep directory of ``python -m ink.run -m OVERRIDES``, resolved once, here: its
    ``${now:}`` and ``${ink.pid:}`` are this process's. Passed on as a literal
    ``hydra.sweep.dir=``, it keeps every job of a parallel sweep (joblib, Ray, Slurm workers, which
    resolve the directory again in their own processes) in the one directory Hydra announces."""
    from omegaconf import OmegaConf

    cfg = _hydra_composed([o for o in overrides if o.startswith(("logs_dir=", "hydra.sweep.dir="))])
    return str(OmegaConf.select(cfg, "hydra.sweep.dir"))


def override_value(text: str) -> str:
    """``text`` as a Hydra override value (quoted where Hydra's grammar needs it)."""
    import re

    if re.fullmatch(r"[\w./@:+-]+", text):
        return text
    return "'" + text.replace("\\", "\\\\").replace("'", "\\'") + "'"


def logs_dir_of(overrides: Sequence[str], config_name: str = "config") -> Path:
    """The ``logs_dir`` a command line's overrides give (its last ``logs_dir=``), else the config's."""
    given = [o.split("=", 1)[1] for o in overrides if o.startswith("logs_dir=")]
    return Path(given[-1] if given else str(compose([], config_name).logs_dir))


def planner_names() -> set[str]:
    """The ``planner=`` choices: every registered planner (InK's own, SoRB's own loop, plug-ins')."""
    return set(C.group_option_names("planner"))


def parse_overrides(items: list[str], planners: list[str]) -> dict[str, list[str]]:
    """``--set`` items as Hydra overrides per planner: ``bwts.iterations=2000`` is
    ``planner.iterations=2000`` for BWTS's runs; any other ``KEY=VALUE`` applies to every run."""
    out: dict[str, list[str]] = {p: [] for p in planners}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise C.ConfigError(f"--set {item!r}: expected PLANNER.KEY=VALUE (e.g. bwts.iterations=2000) or KEY=VALUE")
        head, dot, rest = key.partition(".")
        if dot and (head in out or head in planner_names()):
            if head in out:
                out[head].append(f"planner.{rest}={value}")
        else:
            for p in out:
                out[p].append(item)
    return out


def list_sweep(module: str, jobs: list[list[str]], jobs_file: Path, launcher: str, launcher_set: Sequence[str],
               sweep_dir: Path, *common: str) -> list[str]:
    """The command that runs ``python -m MODULE`` once per override list of ``jobs`` as one Hydra
    multirun through ``hydra/launcher=LAUNCHER`` (the ``ink_list`` sweeper, which reads them from
    ``jobs_file``: written here), jobs in ``sweep_dir/N``; ``common``: overrides of every job."""
    import json
    import sys

    jobs_file.write_text(json.dumps(jobs, indent=1))
    return [sys.executable, "-m", module, "-m", "hydra/sweeper=ink_list", f"hydra.sweeper.runs={jobs_file}",
            f"hydra/launcher={launcher}", *launcher_set, f"hydra.sweep.dir={sweep_dir}", *common]


def command(overrides: Sequence[str], program: str = "python -m ink.run") -> str:
    """The shell command that runs these overrides (of ``program``)."""
    return " ".join([program, *(shlex.quote(o) for o in overrides)])


def train_config(cfg: DictConfig) -> C.TrainConfig:
    """``python -m ink.train``'s options, validated, with the env's own settings filled in."""
    import re

    name = str(cfg.get("name", ""))
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", name) or ".." in name:
        raise C.ConfigError(f"name: {name!r} is not a plain name (letters, digits, '_', '-', '.'; no '/' or '..'): it "
                            "names logs/train/NAME/ and, with install=true, a shipped checkpoint's file")
    tc = C.validate(cfg)
    options = asdict(tc.train)
    options["env"] = C.trained_env(tc.env)  # (OGBench's: its body too)
    if tc.env.name == "pointenv":
        options.update(resize=tc.env.resize, noise=tc.env.noise, substeps=tc.env.substeps)
    if tc.env.name not in MAZE_ENVS:
        raise C.ConfigError(f"env={tc.env.name}: low levels are trained for the continuous envs {MAZE_ENVS}")
    if tc.env.name == "ogbench":  # OGBench's body, in OGBench's arena (ink/lowlevel/arenas.py)
        if options["arena_walls"]:
            raise C.ConfigError("train.arena_walls: OGBench's arena is its own (no walls can be added); use "
                                "train.arena_layouts=[og_medium] to train in one of its mazes")
    if options["maze_eval_seeds"] and tc.env.name != "antmaze":
        raise C.ConfigError("train.maze_eval_seeds: the maze evaluation is the ant's (env=antmaze); use 0 for other envs")
    if options["task"] == "right" and (tc.env.name != "antmaze" or not options["right_starts"]):
        raise C.ConfigError("train.task=right trains the ant's righting from tipping states: it needs env=antmaze and "
                            "train.right_starts=FILE.npz (python -m ink.lowlevel.tipping --out FILE.npz)")
    if options["init_from"]:
        _check_init_from(options["init_from"], options["algo"])
    options["net"] = tuple(options["net"])
    options["arena_layouts"] = tuple(options["arena_layouts"])
    return C.TrainConfig(**options)


def _check_init_from(name: str, algo: str) -> None:
    from ink.lowlevel.policy import CHECKPOINT_DIR, checkpoint_file

    if algo != "ppo":
        raise C.ConfigError("train.init_from: needs train.algo=ppo (the checkpoint holds PPO's actor)")
    path = checkpoint_file(name)
    if not path.is_file():
        names = ", ".join(sorted(p.stem for p in CHECKPOINT_DIR.glob("*.pt")))
        raise C.ConfigError(f"train.init_from={name}: no checkpoint {path}; give a shipped checkpoint's name "
                            f"({names}) or the path of a .pt file")


@functools.lru_cache(maxsize=128)
def _composed(overrides: tuple[str, ...]) -> DictConfig:
    return compose(list(overrides))


def defaults(*overrides: str) -> DictConfig:
    """``compose(overrides)`` composed once per process: the config files' defaults for these group
    options (a compose takes ~0.3 s; replay reads and re-plans thousands of traces with the same
    few options). A copy: the caller may change it."""
    return copy.deepcopy(_composed(tuple(overrides)))


def _group_overrides(cfg: DictConfig) -> tuple[str, ...]:
    return (f"planner={cfg.planner.name}", f"env={cfg.env.name}", f"lowlevel={cfg.lowlevel.name}")


def group_defaults(cfg: DictConfig) -> DictConfig:
    """The config ``conf/`` composes for a (recorded) config's group options, with its schemas."""
    return defaults(*_group_overrides(cfg))


def known_config(cfg: DictConfig) -> tuple[DictConfig, list[str]]:
    """A recorded config (a trace's) without the keys this InK's schemas no longer have, and those
    keys (dotted): an option that was removed since the run was recorded is dropped, not fatal
    (replay says which it dropped; a run that depended on it will not reproduce identically)."""
    try:
        base = _composed(_group_overrides(cfg))  # only read here: no copy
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


#: Options added after runs were first recorded whose default now is not how a run went before
#: they existed: a recorded config without one ran as this value (issue #36 made the point envs'
#: defaults polyline subgoals handed over at 0.45 cells; a trace from before reproduces as it ran).
ABSENT_MEANS: dict[str, Any] = {"env.executor.handover": 0.0, "env.subgoals": "cell"}
_NONE = object()  # OmegaConf.select's default: tells an absent option from a null one


def as_recorded(cfg: DictConfig, base: DictConfig) -> DictConfig:
    """``cfg`` (a recorded config) with each option of :data:`ABSENT_MEANS` that ``base`` (its
    groups' defaults) has and ``cfg`` lacks set to the value it ran with; ``cfg`` itself when none."""
    absent = [k for k in ABSENT_MEANS if OmegaConf.select(base, k, default=_NONE) is not _NONE
              and OmegaConf.select(cfg, k, default=_NONE) is _NONE]
    if not absent:
        return cfg
    out = copy.deepcopy(cfg)
    for k in absent:
        OmegaConf.update(out, k, ABSENT_MEANS[k], force_add=True)
    return out


def typed_config(cfg: DictConfig) -> C.RunConfig:
    """A resolved config (e.g. the one a trace carries) checked against the schemas of its groups;
    an option it predates reads as it ran (:data:`ABSENT_MEANS`)."""
    try:
        base = group_defaults(cfg)
        return C.validate(OmegaConf.merge(base, as_recorded(cfg, base)))
    except (HydraException, OmegaConfBaseException) as exc:
        raise C.ConfigError(f"the recorded config does not fit this InK's schemas: {user_error(exc)}") from None
