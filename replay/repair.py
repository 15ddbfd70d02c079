"""``python -m replay repair TRACE``: a complete, indexed copy of what a killed or corrupt trace holds.

InK's reader recovers the messages before a cut (a SIGKILL, a full disk) or before a chunk that
fails its CRC; other readers do not: a file without MCAP's summary section and footer is refused
by ``rerun mcap info`` and gives no summary to Python's ``mcap.reader.make_reader``, so indexed
readers (Foxglove, rerun's importer) see nothing. The copy is written by InK's own
:class:`ink.trace.TraceWriter` (the same chunks, indexes and summary as a run's trace), with the
recovered messages in their order and log times, the original metadata, and one more metadata
record, ``repaired``, that says from what, how many messages, and why the original stopped. The
copy tells the truth about the run: a goal that was running when the process died still has no
end record (the summary says "interrupted or crashed")."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ink.trace import Trace, TraceWriter, read_trace
from ink.trace.checks import check_trace

REPAIRED_META = "repaired"


@dataclass(frozen=True)
class Repaired:
    source: str
    out: str | None  # None: the trace was whole and sound, nothing written
    messages: int
    reason: str  # why the original stopped, or "" when it was whole

    def text(self) -> str:
        if self.out is None:
            return f"{self.source} is whole and sound: nothing to repair ({self.messages} messages)"
        return (f"wrote {self.out}: the {self.messages} messages recovered from {self.source} "
                f"({self.reason}), complete and indexed")


def default_out(path: Path) -> Path:
    """``DIR/run.mcap`` -> ``DIR/run.repaired.mcap``."""
    return path.with_name(f"{path.stem}.repaired{path.suffix}")


def is_whole(trace: Trace) -> bool:
    return not trace.truncated and not trace.corrupt


def write_copy(trace: Trace, out: Path, reason: str) -> None:
    """Every recovered message of ``trace``, in order, to a new trace file at ``out``."""
    metadata = {name: data for name, data in trace.metadata.items() if name != "ink"}  # the writer writes its own
    metadata[REPAIRED_META] = {"from": trace.path, "messages": str(len(trace.records)), "reason": reason}
    if trace.metadata_damaged:  # the copy's own CRCs pass: it says so, and readers still do not use its config
        metadata[REPAIRED_META]["metadata_damaged"] = trace.metadata_damaged
    # the copy has visual channels where the trace had them (derived anew from its messages)
    visual = bool(trace.visual) or trace.metadata.get("ink", {}).get("visual") == "on"
    with TraceWriter(out, metadata=metadata, visual=visual) as writer:
        for r in trace.records:
            writer.emit(r.message)


def repair(path: str | Path, out: str | Path | None = None) -> Repaired:
    """Repair one trace; refuses (``ValueError``, one line) to write over the trace it reads."""
    source = Path(path)
    trace = read_trace(source)
    check_trace(trace)  # a copy of a malformed trace would be a malformed trace, indexed
    if is_whole(trace):
        return Repaired(str(source), None, len(trace.records), "")
    target = Path(out) if out else default_out(source)
    if target.resolve() == source.resolve():
        raise ValueError(f"--out: {target} is the trace being repaired; give another path")
    reasons = [trace.error] if trace.truncated else []
    reasons += trace.corrupt
    reason = "; ".join(reasons)
    from ink.output import atomic

    with atomic(target) as tmp:
        write_copy(trace, tmp, reason)
        read_back(tmp, target, len(trace.records))
    return Repaired(str(source), str(target), len(trace.records), reason)


def read_back(written: Path, target: Path, messages: int) -> None:
    """The trace just written at ``written`` (to become ``target``) read back whole, sound and with
    its ``messages`` messages, or :class:`ink.output.OutputError`: a full disk can cut a trace
    without its writer saying so, and nothing is called written before it is seen to be."""
    from ink.output import OutputError

    back = read_trace(written)
    if back.truncated or back.corrupt or len(back.records) != messages:
        raise OutputError(f"writing {target}: the file read back holds {len(back.records)} of the {messages} messages "
                          f"({back.error or '; '.join(back.corrupt) or 'short'}): is the disk full? nothing was "
                          "written there")
