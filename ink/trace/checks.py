"""What a trace may hold: its decoded messages checked for sense, and its recorded config read as
literal data. A trace is untrusted data (docs/security.md): it may come from anyone, so a reader
checks it before using it, and a trace that fails is one :class:`TraceError` line naming the
message, its channel and the field.

- :func:`check_trace`: after decoding (msgspec already checked every field's type): exactly one
  ``/world``, first, rectangular, ``resolution >= 1``, at most :data:`MAX_SIDE` cells a side; every
  cell inside it; episodes opened and closed in order, subgoals inside the episode they name;
  env steps that never go back.
- :func:`literal_config`: the recorded config's YAML, at most :data:`MAX_CONFIG_BYTES`, read by
  YAML's safe loader (no tags: ``!!python/...`` is refused, never constructed) into plain dicts,
  lists and scalars; a value holding an OmegaConf interpolation (``${...}``) is refused, so nothing
  a trace says is resolved (``${oc.env:SECRET}`` would read the reader's environment).

The readers' bounds (messages, bytes) are :data:`MAX_MESSAGES` and :data:`MAX_BYTES`, applied by
:func:`ink.trace.mcap_io.read_trace` while it reads.
"""

from __future__ import annotations

from typing import Any

from ink.trace.messages import EpisodeMsg, KnowledgeUpdate, Subgoal, WorldMsg

#: the largest world a reader takes, in knowledge cells a side (OGBench's Giant AntMaze at
#: resolution 4 is 64 x 48): a 4000 x 4000 /world would stall every reader
MAX_SIDE = 1024
#: the most messages a trace may hold (a 100000-goal point-env run holds about 2.5 million)
MAX_MESSAGES = 10_000_000
#: the most decompressed bytes of a trace's chunks a reader takes
MAX_BYTES = 4 << 30
#: the largest recorded config (a run's is a few kB)
MAX_CONFIG_BYTES = 1 << 20


class TraceError(ValueError):
    """The file is not an InK trace, or cannot be read; the message says which and why."""


def _cell_inside(cell: Any, shape: tuple[int, int]) -> bool:
    return len(cell) == 2 and 0 <= cell[0] < shape[1] and 0 <= cell[1] < shape[0]


def _world_problem(w: WorldMsg) -> tuple[str, str] | None:
    """The first thing wrong with a ``/world`` record: its field and why; None when it makes sense."""
    if not w.walls or not w.walls[0]:
        return "walls", "the world has no cells"
    width = len(w.walls[0])
    if len(w.walls) > MAX_SIDE or width > MAX_SIDE:
        return "walls", f"{len(w.walls)} x {width} cells is over the {MAX_SIDE} a side a reader takes"
    for i, row in enumerate(w.walls):
        if len(row) != width:
            return f"walls[{i}]", f"the row has {len(row)} cells, the first {width}: the world must be rectangular"
        if set(row) - {"#", "."}:
            return f"walls[{i}]", "cells are '#' (wall) or '.' (free)"
    if w.resolution < 1:
        return "resolution", f"must be >= 1 knowledge cell a maze cell, got {w.resolution}"
    if not w.layout or any(len(row) != len(w.layout[0]) for row in w.layout):
        return "layout", "the maze must have rows, all as wide"
    if len(w.layout) * w.resolution != len(w.walls) or len(w.layout[0]) * w.resolution != width:
        return "walls", (f"{len(w.walls)} x {width} cells is not the {len(w.layout)} x {len(w.layout[0])} maze at "
                         f"resolution {w.resolution}")
    if not (w.scale > 0) or len(w.origin) != 2:
        return "scale", "the scale must be > 0 and the origin two numbers"
    shape = (len(w.walls), width)
    for name in ("start", "goal"):
        if not _cell_inside(getattr(w, name), shape):
            return name, f"{getattr(w, name)} is not a cell of the {width} x {len(w.walls)} world"
    return None


def _cells(m: Any) -> list[tuple[str, Any]]:
    """Every cell a message names, with its field's path."""
    if isinstance(m, KnowledgeUpdate):
        return [("cell", m.cell)]
    if isinstance(m, EpisodeMsg):
        return [("start", m.start), ("goal", m.goal)]
    out = [("from_cell", m.from_cell), ("cell", m.cell), ("end_cell", m.end_cell)]
    out += [(f"path[{i}]", c) for i, c in enumerate(m.path or [])]
    out += [(f"crossed[{i}]", c) for i, c in enumerate(m.crossed or [])]
    return out


def check_trace(trace: Any) -> None:
    """Raise :class:`TraceError` at the first message of ``trace`` (a :class:`ink.trace.Trace`) that
    makes no sense; a trace with no message at all passes (its readers say why it holds none)."""
    records = trace.records
    if not records:
        return

    def fail(i: int, channel: str, fld: str, why: str) -> None:
        raise TraceError(f"{trace.path}: message {i} on {channel}, field {fld}: {why}; the trace is malformed")

    first = records[0]
    if not isinstance(first.message, WorldMsg):
        fail(0, first.channel, "(channel)", "a trace begins with its /world record")
    world = first.message
    problem = _world_problem(world)
    if problem:
        fail(0, "/world", *problem)
    shape = (len(world.walls), len(world.walls[0]))
    open_goal: int | None = None
    last_goal, last_index, last_step = -1, -1, world.step
    for rec in records[1:]:
        i, m, ch = rec.seq, rec.message, rec.channel
        if isinstance(m, WorldMsg):
            fail(i, ch, "(channel)", "a second /world record: a trace records one world")
        if m.step < last_step:
            fail(i, ch, "step", f"{m.step} is before the previous message's {last_step}: messages are in step order")
        last_step = m.step
        for fld, cell in _cells(m):
            if not _cell_inside(cell, shape):
                fail(i, ch, fld, f"{list(cell)} is not a cell of the {shape[1]} x {shape[0]} world")
        if isinstance(m, EpisodeMsg):
            if m.outcome == "running":
                if open_goal is not None:
                    fail(i, ch, "outcome", f"goal {m.goal_index} starts before goal {open_goal} ended")
                if m.goal_index <= last_goal:
                    fail(i, ch, "goal_index", f"goal {m.goal_index} starts after goal {last_goal}: goals are in order")
                open_goal, last_goal, last_index = m.goal_index, m.goal_index, -1
            else:
                if open_goal is None:
                    fail(i, ch, "outcome", f"ends a goal ({m.outcome!r}) that no /episode record started")
                if m.goal_index != open_goal:
                    fail(i, ch, "goal_index", f"ends goal {m.goal_index} while goal {open_goal} runs")
                open_goal = None
        elif isinstance(m, Subgoal):
            if open_goal is None:
                fail(i, ch, "goal_index", "a /subgoal outside any goal (no /episode record started one)")
            if m.goal_index != open_goal:
                fail(i, ch, "goal_index", f"{m.goal_index}, while goal {open_goal} runs")
            if m.index != last_index + 1:
                fail(i, ch, "index", f"decision {m.index} follows decision {last_index}: decisions are in order")
            last_index = m.index
            if len(m.positions) % 2:
                fail(i, ch, "positions", "an odd number of coordinates (x, y per state)")


# -- the recorded config ---------------------------------------------------------------------------


#: the most values (mappings, lists and scalars, each alias counted where it is used) a recorded
#: config may hold: YAML's aliases can make a few hundred bytes into millions (a run's has ~200)
MAX_CONFIG_VALUES = 20_000


def _count(node: Any, seen: list[int]) -> None:
    seen[0] += 1
    if seen[0] > MAX_CONFIG_VALUES:
        return
    for v in node.values() if isinstance(node, dict) else node if isinstance(node, list) else ():
        _count(v, seen)


def _interpolation(node: Any, prefix: str = "") -> str | None:
    """The dotted key of the first string value (or key) holding ``${``, else None."""
    if isinstance(node, dict):
        for k, v in node.items():
            key = f"{prefix}{k}"
            if "${" in str(k):
                return key
            got = _interpolation(v, key + ".")
            if got:
                return got
    elif isinstance(node, list):
        for j, v in enumerate(node):
            got = _interpolation(v, f"{prefix.rstrip('.')}[{j}].")
            if got:
                return got
    elif isinstance(node, str) and "${" in node:
        return prefix.rstrip(".")
    return None


def literal_config(text: str, where: str) -> dict[str, Any]:
    """A trace's recorded config (its YAML) as plain data; :class:`TraceError` (one line naming
    ``where``, the trace) for YAML that does not parse, a tag, a value that is not a mapping, or an
    interpolation."""
    import yaml

    if len(text) > MAX_CONFIG_BYTES:
        raise TraceError(f"{where}: its recorded config is {len(text)} bytes, over the {MAX_CONFIG_BYTES} a reader takes")
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" (line {mark.line + 1}, column {mark.column + 1})" if mark is not None else ""
        what = getattr(exc, "problem", None) or type(exc).__name__
        raise TraceError(f"{where}: its recorded config is not plain YAML{at}: {what}; the metadata is damaged or "
                         "was not written by InK") from None
    if not isinstance(data, dict):
        raise TraceError(f"{where}: its recorded config is not a mapping of options (got {type(data).__name__})")
    seen = [0]
    _count(data, seen)
    if seen[0] > MAX_CONFIG_VALUES:
        raise TraceError(f"{where}: its recorded config holds over {MAX_CONFIG_VALUES} values (YAML aliases repeat "
                         "them): not a run's config; refused")
    key = _interpolation(data)
    if key:
        raise TraceError(f"{where}: its recorded config's {key} holds an interpolation ('${{...}}'); InK records "
                         "resolved values, and a reader resolves nothing a trace says: refused")
    return data


__all__ = ["MAX_BYTES", "MAX_CONFIG_BYTES", "MAX_MESSAGES", "MAX_SIDE", "TraceError", "check_trace", "literal_config"]
