"""What a trace knew, rebuilt from the trace alone: the world, the episodes, and the knowledge map at
every recorded decision (the ``/knowledge/update`` messages before it, in emission order).

Planners for offline re-evaluation are built from the trace's own config through the factory
(:func:`ink.build.build_planner`), so a candidate that the run used gets exactly its options.
"""

from __future__ import annotations

import glob
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

import numpy as np
from omegaconf import DictConfig, OmegaConf

from ink.build import Seeds, build_planner
from ink.compose import defaults, known_config
from ink.config import trained_env, validate
from ink.plugins import allowed, is_path, map_planners, refused_line
from ink.core.grid import FREE, WALL, Cell, GridMap
from ink.envs.layouts import Layout, parse_layout
from ink.loop.outcome import Outcome
from ink.planners.base import Planner
from ink.record import INTERRUPTED_META
from ink.trace import EpisodeMsg, KnowledgeUpdate, Subgoal, Trace, TraceError, WorldMsg, read_trace
from ink.trace.checks import check_trace, literal_config
from ink.trace.messages import walls_of

VALUES = {"free": FREE, "wall": WALL}


@dataclass
class Episode:
    """One recorded goal: its end record, its decisions, and the map as it was at its start."""

    goal_index: int
    start: Cell
    goal: Cell
    end: EpisodeMsg | None  # None: the run ended (crash, kill) before the goal did
    decisions: list[Subgoal] = field(default_factory=list)
    initial: GridMap | None = None  # the knowledge map when the episode started (before its start cell)

    @property
    def finished(self) -> bool:
        """The goal ran to its end: not cut off by the end of the file (a kill) nor interrupted."""
        return self.end is not None and self.end.outcome != Outcome.INTERRUPTED


@dataclass
class Recorded:
    """A trace, read and rebuilt."""

    path: str
    trace: Trace
    world: WorldMsg
    config: DictConfig  # the run's resolved config (less the options this InK no longer has)
    episodes: list[Episode]
    dropped: list[str] = field(default_factory=list)  # those options (dotted keys)
    notes: list[str] = field(default_factory=list)  # what replay changed to find the run's files (a moved model)

    def dropped_warning(self) -> str:
        """One line naming the recorded options this InK no longer has (empty if none)."""
        if not self.dropped:
            return ""
        return (f"warning: {self.path} records options this InK no longer has ({', '.join(self.dropped)}): "
                "replayed without them")

    @property
    def shape(self) -> tuple[int, int]:
        return (len(self.world.walls), len(self.world.walls[0]))

    @property
    def true_walls(self) -> np.ndarray:
        return walls_of(self.world.walls)

    @property
    def layout(self) -> Layout:
        """The recorded maze (the grid's world for grid runs), to rebuild the env without any file,
        with the recorded start and goal (maze cells) as its pair: a run whose config left them
        null (a layout's standard pair) rebuilds with the cells it ran between."""
        maze = parse_layout("\n".join(self.world.layout), self.world.layout_name)
        r = int(self.world.resolution)
        pair = ((self.world.start[0] // r, self.world.start[1] // r), (self.world.goal[0] // r, self.world.goal[1] // r))
        return Layout(maze.name, maze.walls, pair)

    @property
    def finished(self) -> list[Episode]:
        """The episodes that ran to their end (replay's rows are over these)."""
        return [ep for ep in self.episodes if ep.finished]

    def left_out(self) -> str:
        """A warning naming the goals that did not finish (empty if every goal did)."""
        out = [ep for ep in self.episodes if not ep.finished]
        if not out:
            return ""
        goals = ", ".join(f"{ep.goal_index} ({'cut off' if ep.end is None else ep.end.outcome})" for ep in out)
        return f"warning: {self.path}: {len(out)} unfinished goal{'s' if len(out) > 1 else ''} left out of the rows: goal {goals}"

    def warnings(self) -> list[str]:
        """Every line a command prints before using this trace: cut or corrupt (:attr:`Trace.warning`),
        options this InK no longer has, goals left out; none for a whole, sound trace."""
        lines = self.trace.warning.splitlines()
        if self.trace.truncated and not self.episodes:
            lines.append(f"warning: {self.path}: the trace holds no goal (only its start): nothing to compare or replay")
        return [ln for ln in (*lines, self.dropped_warning(), *self.notes, self.left_out()) if ln]

    @property
    def planner_name(self) -> str:
        return str(self.config.planner.name)

    def maps_at_decisions(self) -> Iterator[tuple[Episode, Subgoal, GridMap]]:
        """Every decision with the knowledge map the planner saw (one map, updated in place, as in
        the run: copy it to keep it)."""
        knowledge = GridMap.unknown(self.shape)
        episodes = iter(self.episodes)
        current: Episode | None = None
        for rec in self.trace.records:
            m = rec.message
            if isinstance(m, EpisodeMsg) and m.outcome == Outcome.RUNNING:
                current = next(episodes)
            elif isinstance(m, KnowledgeUpdate):
                knowledge.set(tuple(m.cell), VALUES[m.value])
            elif isinstance(m, Subgoal):
                assert current is not None
                yield current, m, knowledge


def load(path: str | Path) -> Recorded:
    """A trace read, checked (:func:`ink.trace.checks.check_trace`) and rebuilt; :class:`TraceError`
    (one line, the reader's own cause) for one that is damaged where it matters, malformed, or whose
    config names code the user did not (:func:`recorded_config`)."""
    trace = read_trace(path)
    from replay.repair import REPAIRED_META

    damaged = trace.metadata_damaged or dict(trace.metadata.get(REPAIRED_META) or {}).get("metadata_damaged", "")
    if damaged:
        raise TraceError(f"{path} is corrupt: {damaged}")
    check_trace(trace)
    worlds = trace.on("/world")
    if not worlds:
        stopped = trace.metadata.get(INTERRUPTED_META)
        if stopped:
            raise TraceError(f"{path} has no /world record: the run was interrupted by {stopped.get('signal')} "
                             f"{stopped.get('when', 'before it began')}")
        if trace.truncated:
            raise TraceError(f"{path} has no /world record: {trace.error}")
        raise TraceError(f"{path} has no /world record: the run was killed or cut before it began")
    if "config" not in trace.metadata and trace.truncated:
        raise TraceError(f"{path} has no config metadata: {trace.error}")
    config, dropped = recorded_config(path, trace.metadata)
    episodes: list[Episode] = []
    knowledge = GridMap.unknown((len(worlds[0].walls), len(worlds[0].walls[0])))
    for rec in trace.records:
        m = rec.message
        if isinstance(m, EpisodeMsg):
            if m.outcome == Outcome.RUNNING:
                episodes.append(Episode(m.goal_index, tuple(m.start), tuple(m.goal), None, [], knowledge.copy()))
            elif not episodes or episodes[-1].end is not None:
                raise TraceError(f"{path}: message {rec.seq} ends a goal ({m.outcome!r}) that no /episode record started: "
                                 "the trace is malformed")
            else:
                episodes[-1].end = m
        elif isinstance(m, KnowledgeUpdate):
            knowledge.set(tuple(m.cell), VALUES[m.value])
        elif isinstance(m, Subgoal):
            if not episodes:
                raise TraceError(f"{path}: message {rec.seq} is a /subgoal before any /episode started: the trace is malformed")
            episodes[-1].decisions.append(m)
    notes = locate_model(Path(path), config, trace.metadata.get("lowlevel") or {})
    return Recorded(str(path), trace, worlds[0], config, episodes, dropped, notes)


#: the low-level options that name a model file (lowlevel=sb3's path; a policy's checkpoint given as a path)
MODEL_KEYS = ("path", "checkpoint")


def locate_model(path: Path, config: DictConfig, recorded: dict[str, str]) -> list[str]:
    """Where the run's model file is now: the recorded option as given when that file is there,
    else the first of the recorded resolved path, the trace's directory and the working directory
    that holds a file of that name with the recorded SHA-256 (``config`` is changed to it, and the
    line saying so returned). Nothing is changed when the recording names no file or hash."""
    from ink.record import sha256

    sha = recorded.get("sha256")
    low = config.get("lowlevel") if isinstance(config.get("lowlevel"), DictConfig) else None
    if not sha or low is None:
        return []
    for key in MODEL_KEYS:
        given = low.get(key)
        if not isinstance(given, str) or not given or not Path(given).suffix:  # a shipped checkpoint's name: found by name
            continue
        if Path(given).is_file():
            return []
        name = Path(given).name
        for where in (Path(recorded.get("checkpoint", "")), path.parent / given, path.parent / name, Path.cwd() / name):
            try:
                same = where.is_file() and sha256(where) == sha
            except OSError:
                same = False
            if same:
                low[key] = str(where)
                return [f"note: {path}: lowlevel.{key}={given} is not here; using {where}, whose SHA-256 is the recorded one"]
    return []


def recorded_config(path: str | Path, metadata: dict[str, dict[str, str]]) -> tuple[DictConfig, list[str]]:
    """The run's config from a trace's metadata (:func:`ink.trace.read_metadata` gives it without the
    messages), less the options this InK no longer has, and those options."""
    if "config" not in metadata or "yaml" not in metadata["config"]:
        raise TraceError(f"{path} has no config metadata: it was not written by `python -m ink.run`")
    data = literal_config(metadata["config"]["yaml"], str(path))
    for group in ("planner", "env", "lowlevel"):
        name = data.get(group, {}).get("name") if isinstance(data.get(group), dict) else None
        if (name is not None or group == "planner") and not isinstance(name, str):
            raise TraceError(f"{path}: its recorded config's {group}.name is {name!r}, not a name")
        if name and is_path(name) and not allowed(name):
            raise TraceError(f"{path}: {refused_line(name, group)}")
    return known_config(OmegaConf.create(data))


def trace_names(paths: list[str]) -> list[str]:
    """A distinct short name per trace: its path below the traces' common directory, without the
    suffix (a multirun's ``0/trace``, ``1/trace``, ...: every job's file is ``trace.mcap``), in
    characters a rerun entity path takes."""
    import os
    import re

    full = [str(Path(p).resolve().with_suffix("")) for p in paths]
    common = os.path.commonpath(full) if len(full) > 1 else str(Path(full[0]).parent)
    names = [re.sub(r"[^A-Za-z0-9_-]+", "_", os.path.relpath(f, common) if f != common else Path(f).name) for f in full]
    return [n if names.count(n) == 1 else f"{n}_{i}" for i, n in enumerate(names)]


def trace_paths(items: list[str]) -> list[Path]:
    """Trace files from paths, globs and directories (a Hydra run or multirun directory: every
    ``*.mcap`` below it)."""
    import sys

    out: list[Path] = []
    for item in items:
        matches = [Path(q) for q in sorted(glob.glob(item, recursive=True))] if any(ch in item for ch in "*?[") else [Path(item)]
        for p in matches:
            if p.is_dir():
                found = without_latest_copy(p, sorted(q for q in p.rglob("*.mcap") if q.is_file()))
                if not found and len(matches) > 1:  # one empty directory among a glob's: said, not fatal
                    print(f"warning: {p}: no trace files in this directory; skipped", file=sys.stderr)
                out += found
            else:
                out.append(p)
    if not out:
        raise TraceError(f"no trace files in {' '.join(items)}")
    return out


def without_latest_copy(directory: Path, found: list[Path]) -> list[Path]:
    """``found`` less ``DIRECTORY/run.mcap`` where it is the copy ``ink.run`` publishes of a run whose
    own trace is also below ``directory`` (the same bytes): a logs directory's runs, each once."""
    import filecmp

    latest = directory / "run.mcap"
    if latest not in found:
        return found
    size = latest.stat().st_size
    if any(q != latest and q.stat().st_size == size and filecmp.cmp(q, latest, shallow=False) for q in found):
        return [q for q in found if q != latest]
    return found


#: planner settings that are the experiment's rather than one planner's: a candidate that has them
#: runs with the recorded run's values unless ``--set`` changes them
SHARED_SETTINGS = ("subgoals", "clearance", "tie")


def make_planner_for(rec: Recorded, name: str, overrides: list[str], start: Cell, goal: Cell) -> Planner:
    """Planner ``name`` as the run's config builds it: the recorded planner with its recorded options,
    any other with its ``conf/`` defaults and the recorded :data:`SHARED_SETTINGS`; then ``overrides`` (``planner.KEY=VALUE``); the run's seed.
    A ``planner=`` option that does not plan on the knowledge map (SoRB plans over its replay
    buffer's states) cannot decide on a recorded map: a clear :class:`ConfigError`."""
    from ink.config import ConfigError

    if name == rec.planner_name:  # (re-planning on the map needs the planner, not the run's env or low level)
        _require(rec, "planner")
    found = find_planner(name)
    if found.plugin.build is None:
        raise ConfigError(f"planner={name} does not plan on the knowledge map, so it cannot re-plan a recorded run; "
                          f"the map planners are {', '.join(map_planners())}")
    base = defaults(f"planner={name}")
    layers = [base.planner]
    if name == rec.planner_name:
        layers.append(rec.config.planner)
    else:  # the experiment's settings every path planner shares follow the recording
        layers.append({k: rec.config.planner[k] for k in SHARED_SETTINGS if k in base.planner and k in rec.config.planner})
    layers.append(OmegaConf.from_dotlist(list(overrides)).get("planner", {}))
    base.planner = OmegaConf.merge(*layers)
    return build_planner(validate(base).planner, str(rec.config.env.name), rec.shape, start, goal,
                         Seeds.of(int(rec.config.seed)).planner, recorded_reach(rec))


def find_planner(name: str):
    """The plug-in of ``planner=NAME`` (:func:`ink.plugins.find`), its errors as ConfigErrors."""
    from ink.config import ConfigError
    from ink.plugins import PluginError, find

    try:
        return find(name)
    except PluginError as exc:
        raise ConfigError(str(exc)) from None


PLUGIN_META = {"planner": "plugin", "env": "env_plugin", "lowlevel": "lowlevel_plugin"}  # the trace's metadata of each


def _require(rec: Recorded, kind: str) -> None:
    """The plug-in of the recorded ``kind`` (planner, env, lowlevel) is installed here, from the
    distribution the trace recorded, or a one-line error: the distribution to install (from the
    trace's metadata of it), or the other distribution that now serves the name."""
    from ink.config import ConfigError
    from ink.plugins import PluginError, find, find_env, find_lowlevel, missing_line

    finder = {"planner": find, "env": find_env, "lowlevel": find_lowlevel}[kind]
    name = str(rec.config[kind].name)
    recorded = rec.trace.metadata.get(PLUGIN_META[kind]) or {kind: name}
    try:
        found = finder(name)
    except PluginError as exc:
        if "distributions" in str(exc) or "module path" in str(exc):
            raise ConfigError(f"{rec.path}: {exc}") from None
        raise ConfigError(f"{rec.path}: {missing_line(recorded, kind)}") from None
    was = recorded.get("distribution")
    if was is not None and recorded.get(kind) == name and was != found.distribution:
        raise ConfigError(f"{rec.path}: {kind}={name} was recorded from the distribution {was or '(a module path)'} "
                          f"{recorded.get('version', '')}, and here the name is served by "
                          f"{found.distribution or 'a module path'} {found.version}: another package's code; refused "
                          f"(install {was or 'that module'}, or uninstall {found.distribution})")


def code_changes(meta: dict[str, dict[str, str]]) -> list[str]:
    """A line per recorded plug-in whose code here hashes otherwise than the trace's record of it
    (:func:`ink.plugins.code_sha256`), once per distribution: a code change without a version bump."""
    from ink.plugins import code_sha256

    out, seen = [], set()
    for kind, key in PLUGIN_META.items():
        p = meta.get(key) or {}
        old, source = p.get("sha256"), p.get("source", "")
        if not old or not source:
            continue
        now = code_sha256(source.partition(":")[0])
        what = p.get("distribution") or source
        if now != old and what not in seen:
            seen.add(what)
            out.append(f"the code of {what} {p.get('version', '')} ({kind}={p.get(kind, '?')}) differs from the "
                       f"recording's: sha256 {old[:12]}... recorded, {now[:12] or 'none'}... now")
    return out


def check_plugin(rec: Recorded) -> None:
    """The recorded planner's plug-in is installed here, and on a continuous run its env's and low
    level's, or a one-line error naming the distribution to install."""
    _require(rec, "planner")
    if str(rec.config.env.name) != "grid":  # the config says which plug-ins ran (a /world record may be damaged)
        check_lowlevel(rec)


def check_lowlevel(rec: Recorded) -> None:
    """The recorded env's and low level's plug-ins are installed here, or one line naming what to install."""
    _require(rec, "env")
    _require(rec, "lowlevel")


def recorded_reach(rec: Recorded) -> float:
    """The run's low level's reach in knowledge cells (``planner.subgoals=line_of_sight``): 1 on
    the grid; the scripted and SB3 controllers' ``lowlevel.reach``; a policy's trained distance (its
    checkpoint's metadata, the one the trace names when it still exists). A low level no longer
    installed here: its recorded ``lowlevel.reach`` (a number in the trace: no code of its runs)."""
    import json
    import math

    from ink.config import ConfigError
    from ink.planners.subgoals import reach_in_cells

    if rec.world.env == "grid":
        return 1.0
    try:
        check_lowlevel(rec)
    except ConfigError:
        reach = rec.config.lowlevel.get("reach")
        if isinstance(reach, (int, float)) and not isinstance(reach, bool) and 0 < reach < math.inf:
            return reach_in_cells(float(reach), int(rec.world.resolution))
        raise
    # the recorded settings, with this InK's defaults for newer keys (the planner's plug-in is not needed)
    base = defaults(f"env={rec.config.env.name}", f"lowlevel={rec.config.lowlevel.name}")
    low = validate(OmegaConf.merge(base.lowlevel, rec.config.lowlevel))
    if getattr(low, "reach", None) is not None:  # a low level whose reach is a setting (scripted, sb3)
        reach = float(low.reach)
    else:
        from ink.lowlevel.policy import checkpoint_path, trained_reach  # torch: only for a policy's traces

        named = rec.trace.metadata.get("lowlevel", {}).get("checkpoint")
        path = Path(named) if named and Path(named).is_file() else checkpoint_path(low.checkpoint or trained_env(rec.config.env))
        reach = trained_reach(json.loads(path.with_suffix(".json").read_text()))
    return reach_in_cells(reach, int(rec.world.resolution))
