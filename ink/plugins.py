"""Plug-ins: how InK finds its planners, built-in or a researcher's own, by one mechanism.

A planner registers a :class:`PlannerPlugin` (its name, its schema dataclass, a ``build``
function) under the Python entry-point group ``ink.planners`` of its distribution's
``pyproject.toml``; InK's own planners are registered the same way, in InK's ``pyproject.toml``::

    [project.entry-points."ink.planners"]
    greedy = "ink_greedy:PLUGIN"

Why entry points rather than Hydra's ``_target_``: a ``_target_`` names a class in a YAML file that
must be on Hydra's search path, so a plug-in would need both a package and a config directory
passed on every command line (and replay, which reads a trace, has no command line to take it
from); an entry point is found wherever the distribution is installed, and names the
distribution and version a trace records. The schema goes into Hydra's ConfigStore as
``planner/NAME`` (unless ``conf/planner/NAME.yaml`` gives its values, as for the built-ins), so
``planner=NAME planner.KEY=VALUE`` composes, validates and shows in ``--help`` like a built-in.

A script being tried out needs no packaging: ``planner=my_module:MyPlanner`` (and ``replay compare
--planners my_module:MyPlanner``) imports ``MyPlanner`` from ``my_module`` (on ``sys.path``, as
``python -m`` has it: the working directory is) and uses it as the plug-in: a :class:`PlannerPlugin`,
or a planner class with a ``Schema`` dataclass attribute (built as ``MyPlanner(conf, task)``).

What may run code (docs/security.md): only installed distributions' entry points, and module paths
the user typed. Replay reads traces, which are data: it calls :func:`guard`, after which a
``module:attr`` name is imported only when the user named it (``--planners``, ``--allow-module``, or
the ``INK_ALLOW_MODULES`` environment variable); a name a trace records is refused. A name that
two distributions register is refused too, naming both; each plug-in's code is identified by a
SHA-256 of its top-level package (:func:`code_sha256`), which a trace records and replay checks.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import os
import re
import sys
from dataclasses import dataclass, fields, is_dataclass
from importlib import metadata
from typing import TYPE_CHECKING, Any, Callable, Sequence

if TYPE_CHECKING:  # for types only: the plug-ins' registry is part of the config layer, below the planners
    from ink.planners.base import Planner, Task

GROUP = "ink.planners"
LOWLEVEL_GROUP = "ink.lowlevels"
ENV_GROUP = "ink.envs"


class PluginError(ValueError):
    """A plug-in cannot be found or is not a valid one; the message says which and how to fix it."""


@dataclass(frozen=True)
class PlannerPlugin:
    """A planner as InK registers it.

    ``schema`` is a dataclass of the planner's settings (``planner.KEY``): typed fields with their
    defaults, value checks in ``__post_init__`` (raise :class:`ink.config.ConfigError` naming
    ``planner.KEY``), and a ``name: str`` field. ``build(conf, task)`` makes the planner from a
    schema object and the run's :class:`~ink.planners.base.Task`. ``build=None`` marks a
    ``planner=`` option that does not plan on the knowledge map (SoRB's own loop over states): it
    runs, but cannot re-plan a recorded run."""

    name: str
    schema: type
    build: "Callable[[Any, Task], Planner] | None"
    summary: str = ""  # one line saying what it is

    def __post_init__(self) -> None:
        if not is_dataclass(self.schema) or "name" not in {f.name for f in fields(self.schema)}:
            raise PluginError(f"planner plug-in {self.name!r}: its schema must be a dataclass with a 'name: str' field, "
                              f"got {self.schema!r}")


@dataclass(frozen=True)
class LowLevelPlugin:
    """A low level (the controller the monitored executor drives) as InK registers it, under the
    ``ink.lowlevels`` entry points: ``lowlevel=NAME``.

    ``schema``: a dataclass with ``name``, ``radius`` (knowledge cells: a subgoal is reached within
    it of its centre) and ``reach`` (maze cells: the farthest subgoal it is sent) fields, defaults
    and checks. ``build(conf, task)`` returns ``(controller, weights_file_or_None)``: the controller
    has ``name``, ``trained_reach``, ``start(obs, target)`` and ``act(obs, target) -> action``
    (:class:`ink.lowlevel.continuous.Controller`); ``task`` carries the env (its ``position``,
    ``velocity``, ``goal_observation``, ``action_space``), the env's schema object and the run's
    low-level seed (:class:`ink.lowlevel.builtin.LowLevelTask`)."""

    name: str
    schema: type
    build: "Callable[[Any, Any], tuple[Any, Any]]"
    summary: str = ""

    def __post_init__(self) -> None:
        names = {f.name for f in fields(self.schema)} if is_dataclass(self.schema) else set()
        if not {"name", "radius"} <= names:
            raise PluginError(f"low-level plug-in {self.name!r}: its schema must be a dataclass with 'name' and 'radius' "
                              f"fields, got {self.schema!r}")


@dataclass(frozen=True)
class EnvPlugin:
    """A continuous maze env (a body in a maze) as InK registers it, under the ``ink.envs`` entry
    points: ``env=NAME``. ``schema`` is :class:`ink.config.MazeEnvConf` or a dataclass extending it
    (layout, resolution, start, goal, executor, ...); ``make(conf, layout)`` returns the env, a
    :class:`ink.envs.MazeEnv` (cells <-> positions through its ``abstraction``, ``reset``,
    ``step``, ``position``, ``velocity``, ``failed``; ``goal_observation`` for SB3 models), e.g. a
    subclass of :class:`ink.envs.mujoco.MuJoCoMaze` for a MuJoCo body of one's own. (The grid world
    is not a plug-in: it has no low level.)"""

    name: str
    schema: type
    make: "Callable[[Any, Any], Any]"
    summary: str = ""


@dataclass(frozen=True)
class Found:
    """A registered plug-in and where it comes from (what a trace records)."""

    plugin: Any  # a PlannerPlugin, LowLevelPlugin or EnvPlugin
    distribution: str  # the installed distribution that registers it ('' for a module:attr path)
    version: str
    source: str  # the entry point's value, e.g. "ink_greedy:PLUGIN", or the module:attr path

    @property
    def sha256(self) -> str:
        """The SHA-256 of the code it comes from (:func:`code_sha256` of its module)."""
        return code_sha256(self.source.partition(":")[0])

    def record(self, kind: str = "planner") -> dict[str, str]:
        """The trace's ``plugin`` (``lowlevel_plugin``) metadata of a run with this planner (low level)."""
        return {kind: self.plugin.name, "distribution": self.distribution, "version": self.version,
                "source": self.source, "sha256": self.sha256}


#: the most bytes of source one plug-in's hash reads (a package larger than this is hashed up to it)
HASH_LIMIT = 64 << 20


@functools.cache
def code_sha256(module: str) -> str:
    """A SHA-256 of the code of ``module``'s top-level package: every ``.py`` file under it, in
    sorted order, each hashed with its path relative to the package (a lone module: its file). Found
    without importing anything (``importlib.util.find_spec`` of the top level only); "" when it
    cannot be found. A plug-in whose code changed without a version bump hashes differently."""
    import importlib.util
    from pathlib import Path

    top = module.split(".")[0]
    try:
        spec = importlib.util.find_spec(top)
    except (ImportError, ValueError):
        return ""
    if spec is None or not spec.origin or not os.path.isfile(spec.origin):
        return ""
    origin = Path(spec.origin)
    root = origin.parent if origin.name == "__init__.py" else None
    files = sorted(root.rglob("*.py")) if root is not None else [origin]
    h, read = hashlib.sha256(), 0
    for f in files:
        data = f.read_bytes()[:max(0, HASH_LIMIT - read)]
        read += len(data)
        h.update(str(f.relative_to(root) if root is not None else f.name).encode() + b"\0")
        h.update(hashlib.sha256(data).digest())
    return h.hexdigest()


def _as_plugin(obj: Any, name: str, where: str) -> PlannerPlugin:
    """An entry point's or a module:attr path's object as a :class:`PlannerPlugin`."""
    if isinstance(obj, PlannerPlugin):
        if obj.name != name:
            raise PluginError(f"{where}: registers {obj.name!r} under the name {name!r}; the two must match")
        return obj
    schema = getattr(obj, "Schema", None)
    if isinstance(obj, type) and schema is not None:
        return PlannerPlugin(name, schema, lambda conf, task: obj(conf, task), (obj.__doc__ or "").strip().split("\n")[0])
    raise PluginError(f"{where}: {obj!r} is neither an ink.plugins.PlannerPlugin nor a planner class with a Schema "
                      "dataclass attribute (docs/extending.md)")


def _warn(line: str) -> None:
    print(f"warning: {line}", file=sys.stderr)


#: (group, name) -> "DIST VERSION (SOURCE)" of each distribution registering that name, where two or
#: more do: such a name is refused (which one would run is the order of sys.path, not the user's choice)
CLAIMED: dict[tuple[str, str], list[str]] = {}


def _discover(group: str, what: str, check: Callable[[Any, str, str], Any], needed: str) -> dict[str, Found]:
    """Every plug-in registered under the entry-point ``group``, by name; one that fails to load is
    skipped with one line on stderr (InK's own still work); a name two distributions register is
    left out and noted in :data:`CLAIMED` (using it is a one-line error naming both)."""
    out: dict[str, Found] = {}
    by_name: dict[str, list[Any]] = {}
    for ep in metadata.entry_points(group=group):
        dists = by_name.setdefault(ep.name, [])
        if all((d.dist.name if d.dist else "") != (ep.dist.name if ep.dist else "") for d in dists):
            dists.append(ep)
    for name, eps in by_name.items():
        if len(eps) > 1:
            CLAIMED[(group, name)] = [f"{e.dist.name if e.dist else '?'} {e.dist.version if e.dist else ''} ({e.value})"
                                      for e in eps]
            continue
        ep = eps[0]
        dist = ep.dist.name if ep.dist is not None else ""
        version = ep.dist.version if ep.dist is not None else ""
        where = f"{what} plug-in {ep.name!r} ({ep.value}, from {dist or 'an unknown distribution'})"
        try:
            plugin = check(ep.load(), ep.name, where)
        except Exception as exc:  # a user's broken package must not take InK down
            _warn(f"{where} did not load and is skipped: {type(exc).__name__}: {exc}")
            continue
        out[ep.name] = Found(plugin, dist, version, ep.value)
    if needed not in out:
        raise PluginError(f"InK's own {what}s are not registered (no '{group}' entry points): its install is "
                          "missing or predates them; reinstall with pip install -e .")
    return out


@functools.cache
def registered() -> dict[str, Found]:
    """Every planner registered under the ``ink.planners`` entry points, by name."""
    return _discover(GROUP, "planner", _as_plugin, "dstar")


def _of_type(kind: type) -> Callable[[Any, str, str], Any]:
    """The check that an entry point's object is a ``kind`` registered under its own name."""
    def check(obj: Any, name: str, where: str) -> Any:
        if not isinstance(obj, kind) or obj.name != name:
            raise PluginError(f"{where}: {obj!r} is not an ink.plugins.{kind.__name__} named {name!r} (docs/extending.md)")
        return obj

    return check


@functools.cache
def registered_lowlevels() -> dict[str, Found]:
    """Every low level registered under the ``ink.lowlevels`` entry points, by name."""
    return _discover(LOWLEVEL_GROUP, "low-level", _of_type(LowLevelPlugin), "policy")


@functools.cache
def registered_envs() -> dict[str, Found]:
    """Every continuous env registered under the ``ink.envs`` entry points, by name."""
    return _discover(ENV_GROUP, "env", _of_type(EnvPlugin), "pointenv")


def registry(group: str) -> dict[str, Found]:
    """The registered plug-ins of a config group: ``planner``, ``lowlevel`` or ``env``."""
    return {"planner": registered, "lowlevel": registered_lowlevels, "env": registered_envs}[group]()


ENTRY_GROUPS = {"planner": GROUP, "lowlevel": LOWLEVEL_GROUP, "env": ENV_GROUP}  # config group -> entry points


def claimed(group: str, name: str) -> None:
    """A one-line :class:`PluginError` when two distributions register ``group=name`` (``group``:
    planner, env or lowlevel)."""
    registry(group)  # discovered: CLAIMED is filled
    both = CLAIMED.get((ENTRY_GROUPS[group], name))
    if both:
        raise PluginError(f"{group}={name} is registered by {len(both)} distributions: {'; '.join(both)}; InK will "
                          "not choose between them: uninstall all but one (pip uninstall NAME)")


def _find(known: dict[str, Found], group: str, name: str, also: str = "") -> Found:
    claimed(group, name)
    if name not in known:
        raise PluginError(f"{group}={name}: not registered; choose {also}one of {', '.join(sorted(known))}, or install "
                          "the package that registers it (docs/extending.md)")
    return known[name]


def find_env(name: str) -> Found:
    """The plug-in of ``env=NAME`` (a continuous maze); an unknown name lists the registered ones."""
    return _find(registered_envs(), "env", name, "grid or ")


def find_lowlevel(name: str) -> Found:
    """The plug-in of ``lowlevel=NAME``; an unknown name lists the registered ones."""
    return _find(registered_lowlevels(), "lowlevel", name)


def is_path(name: str) -> bool:
    """``my_module:MyPlanner``, the quick path for a planner not packaged yet."""
    return ":" in name


GUARD_ENV = "INK_GUARD_MODULES"  # "1": this process (and its workers) reads untrusted data: see guard()
ALLOW_ENV = "INK_ALLOW_MODULES"  # the module:attr paths the user allows, comma-separated
_PATH = re.compile(r"[A-Za-z_]\w*(\.[A-Za-z_]\w*)*:[A-Za-z_]\w*")


def guard(typed: Sequence[str] = ()) -> None:
    """From now on, in this process and the processes it starts, import a ``module:attr`` path only
    when it is one of ``typed`` (the names its user typed), or of ``INK_ALLOW_MODULES``: replay's
    commands call this first, so that no name a trace records is imported."""
    allowed = {a for a in os.environ.get(ALLOW_ENV, "").split(",") if a} | {t for t in typed if is_path(t)}
    os.environ[ALLOW_ENV] = ",".join(sorted(allowed))
    os.environ[GUARD_ENV] = "1"


def allowed(name: str) -> bool:
    """Whether the path ``name`` may be imported here (:func:`guard`)."""
    return os.environ.get(GUARD_ENV) != "1" or name in os.environ.get(ALLOW_ENV, "").split(",")


def refused_line(name: str, what: str = "planner") -> str:
    """Why a ``module:attr`` name that the user did not type is not imported, and how to run it."""
    return (f"{what}={name} is a module path, and replay imports nothing that a trace names: to run that module's "
            f"code, name it yourself: --allow-module {name} (compare: --planners {name}) or INK_ALLOW_MODULES={name}")


def _from_path(name: str) -> Found:
    if not _PATH.fullmatch(name):
        raise PluginError(f"planner={name}: not a module path; write module.sub:Attr (Python names, one ':')")
    if not allowed(name):
        raise PluginError(refused_line(name))
    return _import_path(name)


@functools.cache
def _import_path(name: str) -> Found:
    module, _, attr = name.partition(":")
    try:
        obj = getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as exc:
        raise PluginError(f"planner={name}: cannot import {attr} from {module} ({type(exc).__name__}: {exc}); the module "
                          "must be importable from the working directory or the installed packages") from None
    dist = _distribution_of(module)
    version = ""
    if dist:
        try:
            version = metadata.version(dist)
        except metadata.PackageNotFoundError:
            dist = ""
    return Found(_as_plugin(obj, name, f"planner={name}"), dist, version, name)


def _distribution_of(module: str) -> str:
    names = metadata.packages_distributions().get(module.split(".")[0], [])
    return names[0] if names else ""


def find(name: str) -> Found:
    """The plug-in ``planner=NAME`` names (a registered name or a module:attr path); an unknown
    name is a one-line error listing the registered ones."""
    if is_path(name):
        return _from_path(name)
    known = registered()
    claimed("planner", name)
    if name not in known:
        raise PluginError(f"planner={name}: no such planner; choose one of {', '.join(sorted(known))}, install the "
                          "package that registers it, or give a module:Class path (docs/extending.md)")
    return known[name]


def is_map_planner(name: str) -> bool:
    """Whether ``planner=NAME`` plans on the knowledge map (so it can re-plan a recorded run): a
    registered one that does, or a module:attr path, which raises :class:`PluginError` when it
    does not import."""
    try:
        return find(name).plugin.build is not None
    except PluginError:
        if is_path(name):
            raise
        return False


def map_planners() -> list[str]:
    """The registered planners that plan on the knowledge map (every one but SoRB's kind)."""
    return sorted(n for n, f in registered().items() if f.plugin.build is not None)


def missing_line(recorded: dict[str, str], kind: str = "planner") -> str:
    """What to install to replay a trace whose planner (low-level) plug-in, its recorded ``plugin``
    (``lowlevel_plugin``) metadata, is not here."""
    dist, version = str(recorded.get("distribution", "")), str(recorded.get("version", ""))
    name = recorded.get(kind, "?")
    if "distribution" not in recorded:  # a trace from before plug-ins were recorded
        return f"{kind}={name} is not registered here, and the trace does not say which distribution registered it"
    if not dist:
        return (f"{kind}={name} was a module:attr path that cannot be imported here; run from the directory that "
                "has its module (or install it)")
    try:
        here = metadata.version(dist)
    except (metadata.PackageNotFoundError, ValueError):
        return f"{kind}={name} comes from the distribution {dist} {version}, which is not installed: pip install {dist}"
    return (f"{kind}={name}: the trace says it comes from the distribution {dist} {version}; {dist} {here} is "
            f"installed here and registers no {kind} of that name (its plug-in did not load, or the trace's record "
            "is wrong)")


__all__ = ["ALLOW_ENV", "CLAIMED", "claimed", "GUARD_ENV", "allowed", "code_sha256", "guard", "refused_line", "ENV_GROUP", "GROUP", "LOWLEVEL_GROUP", "EnvPlugin", "Found", "LowLevelPlugin", "find_env", "registered_envs", "PlannerPlugin", "PluginError", "find", "find_lowlevel",
           "is_map_planner", "is_path", "map_planners", "missing_line", "registered", "registered_lowlevels", "registry"]
