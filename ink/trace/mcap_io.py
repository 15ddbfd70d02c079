"""Trace files: the messages of :mod:`ink.trace.messages` in MCAP (jsonschema schemas, json messages).

Any MCAP tool reads them (``mcap info``, Foxglove, the Python reader). Log time is the step
(``step * STEP_NS``); messages lie in the file in emission order (one writer, one thread), which
is the total order replay uses. The metadata
records ``ink`` (schema version), ``config``, ``versions``, ``git`` and ``lowlevel`` (the
checkpoint's SHA-256) travel with the trace.

Crash safety: the metadata is written when the file opens and the ``/world`` record is flushed as
soon as it is emitted. After that, chunks are zstd-compressed and written when full or when
``flush_seconds`` (0.5 s) have passed with messages waiting: a background thread flushes them,
so a SIGKILL loses at most the messages of the last ``flush_seconds`` (plus one flush), however
long the run then goes without emitting. Ctrl-C and SIGTERM close the file properly (the writer
is a context manager). :func:`read_trace` recovers everything before a truncation, the messages of
a cut chunk included, and says how much it recovered.
"""

from __future__ import annotations

import io
import os
import struct
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import msgspec
from mcap.exceptions import EndOfFile, McapError
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, get_chunk_data_stream

from ink.trace.messages import BY_CHANNEL, MESSAGE_TYPES, OLDEST_READABLE, SCHEMA_VERSION, WorldMsg, json_schema

STEP_NS = 1_000_000  # one step = 1 ms of log time
PROFILE = "ink"
MAGIC = b"\x89MCAP0\r\n"


# ----------------------------------------------------------------------------------------------
# Writer
# ----------------------------------------------------------------------------------------------


class TraceWriter:
    """Write trace messages to an MCAP file; use as a context manager or call :meth:`close`.
    ``emit`` is the sink the agent loop calls.

    The file is written by the Foxglove SDK's MCAP writer (Rust, about 1 us a message against
    about 8 us for the pure-Python ``mcap`` writer: the message rate of a run makes that the cost
    of tracing); ``mcap`` reads it back."""

    def __init__(self, path: str | os.PathLike, metadata: dict[str, dict[str, str]] | None = None,
                 chunk_size: int = 256 * 1024, flush_seconds: float = 0.5) -> None:
        import foxglove
        from foxglove.mcap import MCAPCompression, MCAPWriteOptions

        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._context = foxglove.Context()  # this trace's own channels, apart from any other sink
        # chunk indexes, message indexes and the summary: indexed readers seek with them, and some
        # need the message indexes (the TypeScript @mcap/core under Foxglove refuses a chunk index
        # without them); they cost 16 bytes a message, uncompressed
        options = MCAPWriteOptions(compression=MCAPCompression.Zstd, profile=PROFILE, chunk_size=chunk_size,
                                   emit_message_indexes=True)
        self._writer = foxglove.open_mcap(self.path, allow_overwrite=True, context=self._context,
                                          writer_options=options)
        self._encode = msgspec.json.Encoder().encode
        self._channels = {t: foxglove.Channel(t.channel, message_encoding="json", context=self._context,
                                              schema=foxglove.Schema(name=t.__name__, encoding="jsonschema",
                                                                     data=msgspec.json.encode(json_schema(t))))
                          for t in MESSAGE_TYPES}
        self._writer.write_metadata("ink", {"schema_version": str(SCHEMA_VERSION)})
        self._lock = threading.Lock()  # the writer is used by the run's thread and the flusher
        self._waiting = False  # messages logged since the last flush
        self.closed = False
        for name, data in (metadata or {}).items():
            self.write_metadata(name, data)
        self._writer.flush()
        self._stop = threading.Event()
        self._flusher = threading.Thread(target=self._flush_every, args=(flush_seconds,), daemon=True,
                                         name=f"trace-flush {self.path.name}")
        self._flusher.start()

    def emit(self, msg: Any) -> None:
        with self._lock:
            if self.closed:
                raise RuntimeError(f"trace {self.path} is already closed")
            self._channels[type(msg)].log(self._encode(msg), log_time=msg.step * STEP_NS)
            self._waiting = True
            if isinstance(msg, WorldMsg):  # the start of the run reaches the file at once
                self._flush_locked()

    def write_metadata(self, name: str, data: dict[str, Any]) -> None:
        """A metadata record (string values), written now: also after messages (the run's end)."""
        with self._lock:
            if self.closed:
                raise RuntimeError(f"trace {self.path} is already closed")
            self._writer.write_metadata(name, {k: str(v) for k, v in data.items()})
            self._flush_locked()

    def _flush_locked(self) -> None:
        self._writer.flush()
        self._waiting = False

    def _flush_every(self, seconds: float) -> None:
        while not self._stop.wait(seconds):
            with self._lock:
                if self.closed:
                    return
                if self._waiting:
                    self._flush_locked()

    def close(self) -> None:
        with self._lock:
            if self.closed:
                return
            self._writer.close()
            for ch in self._channels.values():
                ch.close()
            self.closed = True
        self._stop.set()

    def __enter__(self) -> "TraceWriter":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


# ----------------------------------------------------------------------------------------------
# Reader
# ----------------------------------------------------------------------------------------------


class TraceError(ValueError):
    """The file is not an InK trace, or cannot be read; the message says which and why."""


@dataclass
class TraceRecord:
    channel: str
    seq: int  # emission order: the message's place in the file
    message: Any


@dataclass
class Trace:
    records: list[TraceRecord]  # in emission order (the file's order)
    metadata: dict[str, dict[str, str]]
    truncated: bool  # the file ended before MCAP's footer (crash or kill): what came before is kept
    error: str = ""  # why reading stopped, in words
    path: str = ""
    from_cut_chunk: int = 0  # of the records, how many came out of the chunk the cut went through
    _by_channel: dict[str, list] = field(default_factory=dict, repr=False)

    def on(self, channel: str) -> list[Any]:
        if channel not in self._by_channel:
            self._by_channel[channel] = [r.message for r in self.records if r.channel == channel]
        return self._by_channel[channel]

    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for r in self.records:
            out[r.channel] = out.get(r.channel, 0) + 1
        return out

    @property
    def warning(self) -> str:
        """One line for a truncated trace, else empty."""
        if not self.truncated:
            return ""
        cut = f", {self.from_cut_chunk} of them from the chunk it cut" if self.from_cut_chunk else ""
        return (f"warning: {self.path} is truncated ({self.error}); recovered the {len(self.records)} "
                f"messages before the break{cut}")


def _explain(exc: Exception) -> str:
    """A reader error in words (the decoders' own messages say little: 'unpack requires a buffer')."""
    if isinstance(exc, (struct.error, EOFError, EndOfFile)) or "unpack requires" in str(exc) or "end of" in str(exc).lower():
        return "the file ends in the middle of a record (was the run killed?)"
    if "crc" in str(exc).lower():
        return "a chunk is corrupt (its CRC does not match)"
    return f"the file is damaged after this point ({type(exc).__name__}: {exc})"


def _chunk_records(data: bytes) -> tuple[list[Any], bool]:
    """The schema, channel and message records in a chunk's (decompressed) records, and whether
    they ended cleanly: a cut chunk's data ends inside a record, whose start is kept."""
    stream, out = ReadDataStream(io.BytesIO(data)), []
    while stream.count < len(data):
        if len(data) - stream.count < 9:
            return out, False
        opcode, length = stream.read1(), stream.read8()
        if length > len(data) - stream.count:
            return out, False
        if opcode == Opcode.CHANNEL:
            out.append(Channel.read(stream))
        elif opcode == Opcode.MESSAGE:
            out.append(Message.read(stream, length))
        elif opcode == Opcode.SCHEMA:
            out.append(Schema.read(stream))
        else:
            stream.read(length)
    return out, True


def _cut_chunk(rest: bytes) -> list[Any]:
    """The records that a chunk cut by the end of the file still holds (``rest``: the file from the
    chunk's opcode on): its zstd frame decompressed as far as it goes."""
    head = 1 + 8 + 8 + 8 + 8 + 4
    if len(rest) < head + 4 or rest[0] != Opcode.CHUNK:
        return []
    (name_len,) = struct.unpack_from("<I", rest, head)
    at = head + 4 + name_len + 8
    if len(rest) < at:
        return []
    compression = rest[head + 4:head + 4 + name_len].decode(errors="replace")
    payload = rest[at:]
    if compression == "zstd":
        import zstandard

        try:
            data = zstandard.ZstdDecompressor().decompressobj().decompress(payload)
        except zstandard.ZstdError:
            return []
    elif compression == "":
        data = payload
    else:
        return []
    return _chunk_records(data)[0]


class _Collector:
    """The records of a trace as they are read: channels, their decoders, messages, metadata."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.channels: dict[int, Channel] = {}
        self.decoders: dict[int, Any] = {}
        self.records: list[TraceRecord] = []
        self.metadata: dict[str, dict[str, str]] = {}

    def take(self, rec: Any) -> None:
        path, records = self.path, self.records
        if isinstance(rec, Channel):
            self.channels[rec.id] = rec
            t = BY_CHANNEL.get(rec.topic)
            if t is not None and rec.message_encoding == "json":
                self.decoders[rec.id] = (t, msgspec.json.Decoder(t))
        elif isinstance(rec, Metadata):
            self.metadata[rec.name] = dict(rec.metadata)
            if rec.name == "ink":
                _check_version(path, self.metadata["ink"])
        elif isinstance(rec, Message):
            dec = self.decoders.get(rec.channel_id)
            if dec is None:
                ch = self.channels.get(rec.channel_id)
                raise TraceError(f"{path}: a message on {'unknown channel id ' + str(rec.channel_id) if ch is None else repr(ch.topic)}, "
                                 "which is not an InK channel")
            try:
                records.append(TraceRecord(dec[0].channel, len(records), dec[1].decode(rec.data)))
            except msgspec.ValidationError as exc:
                raise TraceError(f"{path}: message {len(records)} on {dec[0].channel} does not fit "
                                 f"{dec[0].__name__}: {exc}") from None
            except msgspec.DecodeError as exc:
                raise TraceError(f"{path}: message {len(records)} on {dec[0].channel} is not JSON: {exc}") from None


def read_trace(path: str | os.PathLike) -> Trace:
    """Read every message of a trace, strictly typed; a truncated file gives what precedes the
    break (``truncated``, ``warning``), the messages of a chunk the cut went through included.
    Raises :class:`TraceError` for a missing file, a file that is not MCAP, an MCAP file that is
    not an InK trace, a newer schema, or a message that does not fit its type."""
    path = Path(path)
    if not path.is_file():
        raise TraceError(f"no trace file at {path}: run `python -m ink.run` first or give the path of an .mcap file")
    got = _Collector(path)
    take, records, metadata = got.take, got.records, got.metadata

    with open(path, "rb") as f:
        if f.read(len(MAGIC)) != MAGIC:
            raise TraceError(f"{path} is not an MCAP file (it does not start with the MCAP magic bytes)")
        f.seek(0)
        header: Header | None = None
        truncated, error, cut = False, "", 0
        good = 0  # where the last whole record ended
        try:
            for rec in StreamReader(f, emit_chunks=True, record_size_limit=1 << 28).records:
                if isinstance(rec, Header):
                    header = rec
                elif isinstance(rec, Chunk):
                    inside, whole = _chunk_records(get_chunk_data_stream(rec)[0].read(rec.uncompressed_size))
                    if not whole:
                        raise McapError("a chunk's records end inside a record")
                    for r in inside:
                        take(r)
                elif isinstance(rec, Footer):
                    break
                else:
                    take(rec)
                good = f.tell()
        except TraceError:
            raise
        except (McapError, EOFError, struct.error, ValueError, OSError) as exc:
            if header is None:
                raise TraceError(f"{path} is not a valid MCAP file: {_explain(exc)}") from None
            truncated, error = True, _explain(exc)
            f.seek(good)
            before = len(records)
            for r in _cut_chunk(f.read()):
                take(r)
            cut = len(records) - before
        if header is None:
            raise TraceError(f"{path} is not a valid MCAP file: it has no header record")
        if header.profile != PROFILE or "ink" not in metadata and not truncated:
            raise TraceError(f"{path} is an MCAP file but not an InK trace (profile {header.profile!r}, "
                             f"library {header.library!r}); InK traces are written by `python -m ink.run`")
    return Trace(records, metadata, truncated, error, str(path), cut)


def _check_version(path: Path, ink: dict[str, str]) -> None:
    try:
        version = int(ink.get("schema_version", "0"))
    except ValueError:
        version = -1
    if version > SCHEMA_VERSION:
        raise TraceError(f"{path} uses trace schema v{version}, newer than this InK's v{SCHEMA_VERSION}: upgrade InK")
    if version < OLDEST_READABLE:
        raise TraceError(f"{path} uses trace schema v{version}; this InK reads v{OLDEST_READABLE} to "
                         f"v{SCHEMA_VERSION} (re-record the run)")


__all__ = ["MAGIC", "STEP_NS", "Trace", "TraceError", "TraceRecord", "TraceWriter", "read_trace"]
