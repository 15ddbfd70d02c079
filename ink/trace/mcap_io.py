"""Trace files: the messages of :mod:`ink.trace.messages` in MCAP (jsonschema schemas, json messages).

Any MCAP tool reads them (``mcap info``, Foxglove, the Python reader). Beside them, the visual
channels of :mod:`ink.trace.visual` (Foxglove's Protobuf schemas), derived from the same messages,
are what rerun's and Foxglove's own readers draw; the reader here checks their schemas and skips
their content. Log time is the step in seconds (``step * STEP_NS``: the tools' time axes then
count samples; traces before v6 used 1 ms a step); messages lie in the file in emission order (one writer, one thread), which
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
import logging
import os
import struct
import sys
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import msgspec
from mcap.exceptions import EndOfFile, McapError, RecordLengthLimitExceeded
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, DataEnd, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import CRCValidationError, StreamReader, get_chunk_data_stream

from ink.trace.checks import MAX_BYTES, MAX_MESSAGES, TraceError
from ink.trace.messages import (BY_CHANNEL, MESSAGE_TYPES, OLDEST_READABLE, SCHEMA_VERSION, VISUAL_CHANNELS, WorldMsg,
                                json_schema)

STEP_NS = 1_000_000_000  # one step = 1 s of log time (v6; 1 ms before)
PROFILE = "ink"
MAGIC = b"\x89MCAP0\r\n"


# ----------------------------------------------------------------------------------------------
# Writer
# ----------------------------------------------------------------------------------------------


class TraceWriteError(OSError):
    """The trace file could not be written (a full disk, an I/O error): the run must stop, since
    nothing it did from here on would be recorded."""

    def __init__(self, path: Path, reason: str) -> None:
        super().__init__(f"cannot write the trace {path}: {reason}")
        self.path, self.reason = path, reason


class _FailedWrites(logging.Filter):
    """The Foxglove writer reports a failed write while a message is logged as a warning on its
    ``foxglove.log_sink_set`` logger (and then one per message after it), not as an exception: the
    writer logging in this thread is told, and the warnings are not shown."""

    active = threading.local()

    def filter(self, record: logging.LogRecord) -> bool:
        writer = getattr(self.active, "writer", None)
        if writer is None or "error logging message" not in record.getMessage():
            return True
        if writer.failure is None:
            writer.failure = _reason(record.getMessage())
        return False


def _disk_hint(path: Path) -> str:
    """' No space left' when the trace's file system is full (the writer's flush error does not say)."""
    import shutil

    try:
        return " No space left" if shutil.disk_usage(path.parent).free < 64 * 1024 else ""
    except OSError:
        return ""


def _reason(text: str) -> str:
    """A writer's error in words."""
    if "StorageFull" in text or "No space left" in text or "os error 28" in text:
        return "disk full"
    return f"write failed ({text.split(': ', 1)[-1][:120]})"


logging.getLogger("foxglove.log_sink_set").addFilter(_FailedWrites())


class TraceWriter:
    """Write trace messages to an MCAP file; use as a context manager or call :meth:`close`.
    ``emit`` is the sink the agent loop calls.

    The file is written by the Foxglove SDK's MCAP writer (Rust, about 1 us a message against
    about 8 us for the pure-Python ``mcap`` writer: the message rate of a run makes that the cost
    of tracing); ``mcap`` reads it back."""

    def __init__(self, path: str | os.PathLike, metadata: dict[str, dict[str, str]] | None = None,
                 chunk_size: int = 256 * 1024, flush_seconds: float = 0.5, visual: bool = True) -> None:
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
        self._writer.write_metadata("ink", {"schema_version": str(SCHEMA_VERSION), "visual": "on" if visual else "off"})
        self._visual = None
        if visual:
            from ink.trace.visual import Visual

            self._visual = Visual(self._context, STEP_NS)
        self._lock = threading.Lock()  # the writer is used by the run's thread and the flusher
        self._waiting = False  # messages logged since the last flush
        self.closed = False
        self.failure: str | None = None  # why a write failed (then every later emit raises TraceWriteError)
        for name, data in (metadata or {}).items():
            self.write_metadata(name, data)
        self._writer.flush()
        self._stop = threading.Event()
        self._flusher = threading.Thread(target=self._flush_every, args=(flush_seconds,), daemon=True,
                                         name=f"trace-flush {self.path.name}")
        self._flusher.start()

    def emit(self, msg: Any) -> None:
        """Log one message; raises :class:`TraceWriteError` once a write has failed (here or in the
        flusher), so the run stops at the first message it could not record."""
        with self._lock:
            if self.closed:
                raise RuntimeError(f"trace {self.path} is already closed")
            self._raise_failure()
            _FailedWrites.active.writer = self
            try:
                self._channels[type(msg)].log(self._encode(msg), log_time=msg.step * STEP_NS)
                if self._visual is not None:
                    try:
                        self._visual.take(msg)
                    except Exception as exc:  # noqa: BLE001 - a derived picture must never cost the record
                        self._visual = None
                        print(f"warning: {self.path}: its visual channels stop at step {msg.step} "
                              f"({type(exc).__name__}: {exc}); InK's own channels go on", file=sys.stderr)
            finally:
                _FailedWrites.active.writer = None
            self._raise_failure()
            self._waiting = True
            if isinstance(msg, WorldMsg):  # the start of the run reaches the file at once
                self._flush_locked()
                self._raise_failure()

    def _raise_failure(self) -> None:
        if self.failure is not None:
            raise TraceWriteError(self.path, self.failure)

    def write_metadata(self, name: str, data: dict[str, Any]) -> None:
        """A metadata record (string values), written now: also after messages (the run's end)."""
        with self._lock:
            if self.closed:
                raise RuntimeError(f"trace {self.path} is already closed")
            self._raise_failure()
            try:
                self._writer.write_metadata(name, {k: str(v) for k, v in data.items()})
            except RuntimeError as exc:  # FoxgloveError: an I/O error
                self._failed(exc)
            self._flush_locked()
            self._raise_failure()

    def _flush_locked(self) -> None:
        """Write what is waiting; a failed write is remembered (:attr:`failure`), not raised here
        (the flusher thread must not die with a traceback): the next emit raises it."""
        if self.failure is not None:
            return
        try:
            self._writer.flush()
        except RuntimeError as exc:  # FoxgloveError: "MCAP error: I/O error from writing ..."
            self._failed(exc)
        self._waiting = False

    def _failed(self, exc: Exception) -> None:
        """Remember the first failed write (a FoxgloveError, whose text may not say the disk is full)."""
        self.failure = self.failure or _reason(str(exc) + _disk_hint(self.path))

    def _flush_every(self, seconds: float) -> None:
        while not self._stop.wait(seconds):
            with self._lock:
                if self.closed or self.failure is not None:
                    return
                if self._waiting:
                    self._flush_locked()

    def close(self) -> None:
        with self._lock:
            if self.closed:
                return
            try:
                if self._visual is not None and self.failure is None:
                    _FailedWrites.active.writer = self
                    try:
                        self._visual.close()
                    except Exception as exc:  # noqa: BLE001 - as in emit: the picture never costs the record
                        print(f"warning: {self.path}: its visual channels' last frame was not written "
                              f"({type(exc).__name__}: {exc})", file=sys.stderr)
                    finally:
                        _FailedWrites.active.writer = None
                self._writer.close()
            except RuntimeError as exc:  # a failed write: what reached the file is a readable prefix
                self._failed(exc)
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
    #: CRC failures that did not stop the reading (the data section's records outside the chunks,
    #: the summary section), one line each; a chunk that fails its CRC ends the records instead
    corrupt: list[str] = field(default_factory=list)
    bad_chunk: bool = False  # the records end where a chunk failed its CRC (or its decompression), not at a cut
    #: why the metadata (the recorded config) is not to be used: the data section fails its CRC; "" if sound
    metadata_damaged: str = ""
    #: the visual channels (:mod:`ink.trace.visual`) and how many messages each holds; their
    #: content is not read (empty for traces before v6, and for runs with visual=false)
    visual: dict[str, int] = field(default_factory=dict)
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
        """One line for a trace that is not whole and sound (truncated, or failing a CRC), else empty."""
        lines = []
        if self.truncated:
            cut = f", {self.from_cut_chunk} of them from the chunk it cut" if self.from_cut_chunk else ""
            what = "is corrupt" if self.bad_chunk else "is truncated"
            lines.append(f"warning: {self.path} {what} ({self.error}); recovered the {len(self.records)} "
                         f"messages before the break{cut}")
        lines += [f"warning: {self.path} is corrupt: {c}" for c in self.corrupt]
        return "\n".join(lines)


#: the largest record (a chunk, compressed or not) a reader takes
CHUNK_LIMIT = 1 << 28


def _explain(exc: Exception) -> str:
    """A reader error in words (the decoders' own messages say little: 'unpack requires a buffer')."""
    # (a kill mid-write can also leave a record length with no record behind it)
    if isinstance(exc, (struct.error, EOFError, EndOfFile, RecordLengthLimitExceeded)) or "unpack requires" in str(exc) or "end of" in str(exc).lower():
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
        self.schemas: dict[int, str] = {}  # schema id -> name
        self.visual: dict[str, int] = {}  # visual channel -> its messages (their content is not read)
        self._visual_ids: dict[int, str] = {}
        self._skipped = 0  # the visual channels' messages, counted toward MAX_MESSAGES

    def take(self, rec: Any) -> None:
        path, records = self.path, self.records
        if isinstance(rec, Schema):
            self.schemas[rec.id] = rec.name
        elif isinstance(rec, Channel):
            self.channels[rec.id] = rec
            t = BY_CHANNEL.get(rec.topic)
            if t is not None and rec.message_encoding == "json":
                self.decoders[rec.id] = (t, msgspec.json.Decoder(t))
            elif rec.topic in VISUAL_CHANNELS:
                schema, encoding = self.schemas.get(rec.schema_id, ""), VISUAL_CHANNELS[rec.topic][1]
                if (schema, rec.message_encoding) != VISUAL_CHANNELS[rec.topic]:
                    raise TraceError(f"{path}: channel {rec.topic!r} holds {schema or 'no schema'!r} "
                                     f"({rec.message_encoding}); InK's visual channel {rec.topic} holds "
                                     f"{VISUAL_CHANNELS[rec.topic][0]} ({encoding})")
                self._visual_ids[rec.id] = rec.topic
                self.visual.setdefault(rec.topic, 0)
        elif isinstance(rec, Metadata):
            self.metadata[rec.name] = dict(rec.metadata)
            if rec.name == "ink":
                _check_version(path, self.metadata["ink"])
        elif isinstance(rec, Message):
            if len(records) + self._skipped >= MAX_MESSAGES:
                raise TraceError(f"{path} holds over {MAX_MESSAGES} messages, the most a reader takes "
                                 "(ink.trace.checks.MAX_MESSAGES)")
            dec = self.decoders.get(rec.channel_id)
            if dec is None and rec.channel_id in self._visual_ids:
                self.visual[self._visual_ids[rec.channel_id]] += 1  # drawn by the tools; replay reads the JSON
                self._skipped += 1
                return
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
    path = _trace_file(path)
    got = _Collector(path)
    take, records, metadata = got.take, got.records, got.metadata

    with _open_mcap(path) as f:
        header: Header | None = None
        truncated, error, cut = False, "", 0
        corrupt: list[str] = []
        bad_chunk = False
        good = 0  # where the last whole record ended
        chunks = inflated = 0
        metadata_damaged = ""
        try:
            for rec in StreamReader(f, emit_chunks=True, record_size_limit=CHUNK_LIMIT).records:
                if isinstance(rec, Header):
                    header = rec
                elif isinstance(rec, Chunk):
                    chunks += 1
                    inflated += rec.uncompressed_size
                    if rec.uncompressed_size > CHUNK_LIMIT or inflated > MAX_BYTES:  # damaged, or a bomb
                        truncated, bad_chunk = True, True
                        error = (f"chunk {chunks} at byte {good} declares {rec.uncompressed_size} bytes decompressed, "
                                 f"over the {CHUNK_LIMIT} a chunk (or {MAX_BYTES} a trace) may hold: it and the "
                                 "messages after it are not used")
                        break
                    data = _chunk_data(rec, chunks, good)
                    if isinstance(data, str):  # a corrupt chunk: it and what follows are not used
                        truncated, error, bad_chunk = True, data, True
                        break
                    inside, whole = _chunk_records(data)
                    if not whole:
                        raise McapError("a chunk's records end inside a record")
                    for r in inside:
                        take(r)
                elif isinstance(rec, DataEnd):
                    damaged = _data_section_check(f, good, rec)
                    corrupt += damaged
                    metadata_damaged = damaged[0] if damaged else ""
                elif isinstance(rec, Footer):
                    corrupt += _summary_check(f, rec)
                    break
                else:
                    take(rec)
                good = f.tell()
        except TraceError:
            raise
        except (McapError, EOFError, struct.error, ValueError, OSError, MemoryError, OverflowError) as exc:
            if header is None:
                raise TraceError(f"{path} is not a valid MCAP file: {_explain(exc)}") from None
            truncated, error = True, _explain(exc)
            f.seek(good)
            before = len(records)
            for r in _cut_chunk(f.read()):
                take(r)
            cut = len(records) - before
        _check_ink(path, header, metadata, truncated)
    return Trace(records, metadata, truncated, error, str(path), cut, corrupt, bad_chunk, metadata_damaged, got.visual)


def read_metadata(path: str | os.PathLike) -> dict[str, dict[str, str]]:
    """The metadata records at the head of a trace (``ink``, ``config``, ``versions``, the plug-ins,
    ``git``, ``machine``, ``lowlevel``) without reading its messages: what a command over thousands
    of traces needs before any work (a few kB per trace). Raises :class:`TraceError` as
    :func:`read_trace` does for a missing file, a file that is not MCAP or not an InK trace, and a
    newer schema; the messages are not checked (their CRCs and types: :func:`read_trace`)."""
    path = _trace_file(path)
    metadata: dict[str, dict[str, str]] = {}
    header: Header | None = None
    truncated = False
    with _open_mcap(path) as f:
        try:
            for rec in StreamReader(f, emit_chunks=True, record_size_limit=CHUNK_LIMIT).records:
                if isinstance(rec, Header):
                    header = rec
                elif isinstance(rec, Metadata):
                    metadata[rec.name] = dict(rec.metadata)
                    if rec.name == "ink":
                        _check_version(path, metadata["ink"])
                else:  # the writer puts the metadata before the first chunk
                    break
        except TraceError:
            raise
        except (McapError, EOFError, struct.error, ValueError, OSError, MemoryError, OverflowError) as exc:
            if header is None:
                raise TraceError(f"{path} is not a valid MCAP file: {_explain(exc)}") from None
            truncated = True
        if not truncated:
            _check_data_section(path, f)
    _check_ink(path, header, metadata, truncated)
    return metadata


def _check_data_section(path: Path, f: Any) -> None:
    """:class:`TraceError` when a whole file's data section fails its CRC: the metadata records
    (the recorded config) carry no CRC of their own, so a reader does not use them then. The
    DataEnd record is found from the footer (before the summary, or before the footer)."""
    size = f.seek(0, os.SEEK_END)
    tail = 1 + 8 + 20 + len(MAGIC)
    if size < len(MAGIC) + tail + 13:
        return
    f.seek(size - tail)
    footer = f.read(tail)
    if footer[0] != Opcode.FOOTER or footer[-len(MAGIC):] != MAGIC:
        return  # no footer: a cut file, which read_trace names
    summary_start = struct.unpack_from("<Q", footer, 9)[0]
    data_end_at = (summary_start or size - tail) - 13
    if not len(MAGIC) <= data_end_at < size:
        return
    f.seek(data_end_at)
    rec = f.read(13)
    if rec[0] != Opcode.DATA_END:
        return
    (crc,) = struct.unpack_from("<I", rec, 9)
    if crc and _crc(f, 0, data_end_at) != crc:
        damaged = read_trace(path).metadata_damaged  # set where every chunk passes its own CRC: a chunk's flip is its own
        if damaged:
            raise TraceError(f"{path} is corrupt: {damaged}")


def _trace_file(path: str | os.PathLike) -> Path:
    path = Path(path)
    if not path.is_file():
        raise TraceError(f"no trace file at {path}: run `python -m ink.run` first or give the path of an .mcap file")
    return path


def _open_mcap(path: Path) -> Any:
    """The file, open for reading at its start, once it is seen to begin with MCAP's magic bytes."""
    f = open(path, "rb")
    if f.read(len(MAGIC)) != MAGIC:
        f.close()
        raise TraceError(f"{path} is not an MCAP file (it does not start with the MCAP magic bytes)")
    f.seek(0)
    return f


def _check_ink(path: Path, header: Header | None, metadata: dict[str, dict[str, str]], truncated: bool) -> None:
    if header is None:
        raise TraceError(f"{path} is not a valid MCAP file: it has no header record")
    if header.profile != PROFILE or "ink" not in metadata and not truncated:
        raise TraceError(f"{path} is an MCAP file but not an InK trace (profile {header.profile!r}, "
                         f"library {header.library!r}); InK traces are written by `python -m ink.run`")


def _chunk_data(chunk: Chunk, number: int, at: int) -> bytes | str:
    """A chunk's records, decompressed and checked against the CRC the writer stored; a line
    saying why instead where they cannot be trusted."""
    where = f"chunk {number} at byte {at}"
    try:
        data = get_chunk_data_stream(chunk, validate_crc=True)[0].read(chunk.uncompressed_size)
    except CRCValidationError:
        return f"{where} fails its CRC: it and the messages after it are not used"
    except Exception as exc:  # noqa: BLE001 - zstd's or mcap's error on damaged bytes, whichever it is
        return f"{where} cannot be decompressed ({type(exc).__name__}): it and the messages after it are not used"
    if len(data) != chunk.uncompressed_size:
        return f"{where} fails its CRC: it and the messages after it are not used"
    return data


def _data_section_check(f: Any, data_end_at: int, rec: DataEnd) -> list[str]:
    """The data section's CRC (every byte before the DataEnd record): it covers the header and the
    metadata records (the recorded config), which carry no CRC of their own."""
    if not rec.data_section_crc or _crc(f, 0, data_end_at) == rec.data_section_crc:
        return []
    return ["its data section fails its CRC, though every chunk passes its own: a record outside the chunks "
            "(the header or the metadata: config, versions, checkpoint) is damaged, so its config is not used"]


def _crc(f: Any, start: int, length: int, block: int = 1 << 20) -> int:
    """The CRC-32 of ``length`` bytes of ``f`` from ``start``, read a block at a time; ``f`` is left where it was."""
    import zlib

    here, crc = f.tell(), 0
    f.seek(start)
    while length > 0:
        data = f.read(min(block, length))
        if not data:
            break
        crc, length = zlib.crc32(data, crc), length - len(data)
    f.seek(here)
    return crc


def _summary_check(f: Any, footer: Footer) -> list[str]:
    """The summary section's CRC (its indexes, which indexed readers seek with)."""
    if not footer.summary_crc or not footer.summary_start:
        return []
    here = f.tell()
    footer_at = f.seek(0, os.SEEK_END) - len(MAGIC) - (1 + 8 + 8 + 8 + 4)  # the footer record, then the magic
    f.seek(here)
    # the summary section, then the footer up to (not with) its own CRC
    if _crc(f, footer.summary_start, footer_at - footer.summary_start + 1 + 8 + 8 + 8) == footer.summary_crc:
        return []
    return ["its summary section (the indexes) fails its CRC: indexed readers may misread the file "
            "(InK read the data section, which passes)"]


def _check_version(path: Path, ink: dict[str, str]) -> None:
    raw = ink.get("schema_version", "0")
    try:
        version = int(raw)
    except ValueError:
        raise TraceError(f"{path}: its trace schema version {raw!r} is not a number: the file was not written "
                         "by InK, or its metadata is damaged") from None
    if version > SCHEMA_VERSION:
        raise TraceError(f"{path} uses trace schema v{version}, newer than this InK's v{SCHEMA_VERSION}: upgrade InK")
    if version < OLDEST_READABLE:
        raise TraceError(f"{path} uses trace schema v{version}; this InK reads v{OLDEST_READABLE} to "
                         f"v{SCHEMA_VERSION} (re-record the run)")


__all__ = ["MAGIC", "STEP_NS", "Trace", "TraceError", "TraceRecord", "TraceWriteError", "TraceWriter", "read_metadata",
           "read_trace"]
