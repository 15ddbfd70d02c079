"""The trace: one typed record per channel, written to MCAP (jsonschema schemas, json messages).

This module owns the schema. Every message type is a dataclass with a ``channel`` class variable;
its JSON Schema is derived from its fields, so writer, reader, replay and tests share one
definition. Files are readable by any MCAP tool (``mcap info``, Foxglove, the Python reader).

Log time is derived from the step index (``step * STEP_NS``) so traces replay in step order;
publish time is the wall clock. Chunks are small and flushed as they fill, so a crash loses at
most the last chunk; :class:`TraceReader` recovers everything before a truncation.
"""

from __future__ import annotations

import dataclasses
import json
import os
import struct
import time
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

from mcap.exceptions import McapError
from mcap.records import Channel, Message, Metadata
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

STEP_NS = 1_000_000  # one step = 1 ms of log time
PROFILE = "ink"
MAGIC = b"\x89MCAP0\r\n"


# ----------------------------------------------------------------------------------------------
# Message types, one per channel
# ----------------------------------------------------------------------------------------------


@dataclass
class Subgoal:
    """The next cell the planner chose."""

    channel: ClassVar[str] = "/subgoal"
    step: int
    cell: list[int]
    planner: str
    goal_index: int = 0
    from_cell: list[int] | None = None  # where the decision was made
    seconds: float = 0.0  # planning time of this decision
    expected_cost: float | None = None  # the planner's own estimate of the steps to the goal
    work: int = 0  # nodes expanded or search iterations


@dataclass
class LowLevelState:
    """One low-level state: position (and, for the ant, torso orientation and joint positions)."""

    channel: ClassVar[str] = "/lowlevel/state"
    step: int
    position: list[float]
    cell: list[int]
    orientation: list[float] | None = None
    joints: list[float] | None = None


@dataclass
class MonitorEventMsg:
    """A monitor report: ``bump`` (wall at cell), ``reached``, ``stalled``, ``timeout``, ``failed``."""

    channel: ClassVar[str] = "/monitor/event"
    step: int
    kind: str
    cell: list[int]


@dataclass
class KnowledgeUpdate:
    """A cell of the knowledge map changed to ``value`` ("free" / "wall")."""

    channel: ClassVar[str] = "/knowledge/update"
    step: int
    cell: list[int]
    value: str


@dataclass
class BeliefSize:
    """Size of the belief set the planner reasoned over for one decision."""

    channel: ClassVar[str] = "/planner/belief_size"
    step: int
    size: int
    planner: str


@dataclass
class EpisodeMsg:
    """Start (outcome "running") and end of one start-goal episode."""

    channel: ClassVar[str] = "/episode"
    step: int
    start: list[int]
    goal: list[int]
    outcome: str
    steps: int
    samples: int = 0
    seconds: float = 0.0
    goal_index: int = 0
    grid_shape: list[int] | None = None
    message: str = ""  # why the goal ended so (no path, step cap, the error's message, ...)


MESSAGE_TYPES: tuple[type, ...] = (Subgoal, LowLevelState, MonitorEventMsg, KnowledgeUpdate, BeliefSize, EpisodeMsg)
BY_CHANNEL: dict[str, type] = {t.channel: t for t in MESSAGE_TYPES}
TraceMessage = Subgoal | LowLevelState | MonitorEventMsg | KnowledgeUpdate | BeliefSize | EpisodeMsg


def _json_type(tp: Any) -> dict[str, Any]:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        inner = _json_type(args[0])
        return {"anyOf": [inner, {"type": "null"}]}
    if origin is list:
        return {"type": "array", "items": _json_type(typing.get_args(tp)[0])}
    return {"type": {int: "integer", float: "number", str: "string", bool: "boolean"}[tp]}


def json_schema(msg_type: type) -> dict[str, Any]:
    """The JSON Schema of a message type, derived from its dataclass fields."""
    hints = typing.get_type_hints(msg_type)
    fields = dataclasses.fields(msg_type)
    return {
        "title": msg_type.__name__,
        "description": (msg_type.__doc__ or "").strip(),
        "type": "object",
        "properties": {f.name: _json_type(hints[f.name]) for f in fields},
        "required": [f.name for f in fields if f.default is dataclasses.MISSING],
    }


def to_dict(msg: Any) -> dict[str, Any]:
    return dataclasses.asdict(msg)


def from_dict(msg_type: type, data: dict[str, Any]) -> Any:
    names = {f.name for f in dataclasses.fields(msg_type)}
    return msg_type(**{k: v for k, v in data.items() if k in names})


# ----------------------------------------------------------------------------------------------
# Writer
# ----------------------------------------------------------------------------------------------


class TraceWriter:
    """Write trace messages to an MCAP file; use as a context manager or call :meth:`close`.

    ``emit`` is the sink the agent loop calls; nothing is buffered beyond the current small chunk,
    and the chunk is flushed every ``flush_every`` messages so a crash loses little.
    """

    def __init__(self, path: str | os.PathLike, metadata: dict[str, dict[str, str]] | None = None,
                 chunk_size: int = 16 * 1024, flush_every: int = 64) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "wb")
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile=PROFILE, library="ink")
        self._channels: dict[str, int] = {}
        self._count = 0
        self._flush_every = flush_every
        self.closed = False
        for t in MESSAGE_TYPES:
            schema_id = self._writer.register_schema(
                name=t.__name__, encoding="jsonschema", data=json.dumps(json_schema(t)).encode()
            )
            self._channels[t.channel] = self._writer.register_channel(
                topic=t.channel, message_encoding="json", schema_id=schema_id
            )
        for name, data in (metadata or {}).items():
            self._writer.add_metadata(name, {k: str(v) for k, v in data.items()})
        self._writer.flush()

    def emit(self, msg: Any) -> None:
        if self.closed:
            raise RuntimeError(f"trace {self.path} is already closed")
        channel = type(msg).channel
        self._writer.add_message(
            channel_id=self._channels[channel],
            log_time=int(msg.step) * STEP_NS,
            publish_time=time.time_ns(),
            data=json.dumps(to_dict(msg), separators=(",", ":")).encode(),
            sequence=self._count,
        )
        self._count += 1
        if self._count % self._flush_every == 0:
            self._writer.flush()

    def close(self) -> None:
        if not self.closed:
            self._writer.finish()
            self._file.close()
            self.closed = True

    def __enter__(self) -> "TraceWriter":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


# ----------------------------------------------------------------------------------------------
# Reader
# ----------------------------------------------------------------------------------------------


class TraceError(ValueError):
    """The file is not an InK MCAP trace, or cannot be read."""


@dataclass
class TraceRecord:
    channel: str
    log_time: int
    message: Any  # a message dataclass for known channels, else the decoded JSON dict


@dataclass
class Trace:
    records: list[TraceRecord]
    metadata: dict[str, dict[str, str]]
    truncated: bool  # the file ended before MCAP's footer (crash or kill): what came before is kept
    error: str = ""

    def on(self, channel: str) -> list[Any]:
        return [r.message for r in self.records if r.channel == channel]

    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for r in self.records:
            out[r.channel] = out.get(r.channel, 0) + 1
        return out


def read_trace(path: str | os.PathLike) -> Trace:
    """Read every message of a trace; recovers what precedes a truncation instead of failing.

    Raises :class:`TraceError` for a missing file or a file that is not MCAP.
    """
    path = Path(path)
    if not path.is_file():
        raise TraceError(f"no trace file at {path}: run `python -m ink.run` first or give the path of an .mcap file")
    with open(path, "rb") as f:
        head = f.read(len(MAGIC))
        if head != MAGIC:
            raise TraceError(f"{path} is not an MCAP file (it does not start with the MCAP magic bytes)")
        f.seek(0)
        channels: dict[int, Channel] = {}
        records: list[TraceRecord] = []
        metadata: dict[str, dict[str, str]] = {}
        truncated, error, ended = False, "", False
        try:
            for rec in StreamReader(f, record_size_limit=1 << 28).records:
                if isinstance(rec, Channel):
                    channels[rec.id] = rec
                elif isinstance(rec, Metadata):
                    metadata[rec.name] = dict(rec.metadata)
                elif isinstance(rec, Message):
                    ch = channels.get(rec.channel_id)
                    if ch is None:
                        raise TraceError(f"{path}: message on unknown channel id {rec.channel_id}")
                    data = json.loads(rec.data) if ch.message_encoding == "json" else rec.data
                    t = BY_CHANNEL.get(ch.topic)
                    msg = from_dict(t, data) if t is not None and isinstance(data, dict) else data
                    records.append(TraceRecord(ch.topic, rec.log_time, msg))
            ended = True
        except TraceError:
            raise
        except (McapError, EOFError, struct.error, ValueError) as exc:
            # A crash or kill leaves a file without its footer, often mid-record: keep what came before.
            truncated, error = True, f"{type(exc).__name__}: {exc}"
        if ended and not records and not channels:
            raise TraceError(f"{path} holds no InK channels")
    records.sort(key=lambda r: r.log_time)
    return Trace(records, metadata, truncated, error)
