"""Re-execute a run from its trace alone and compare the message streams (``python -m replay reproduce``).

The trace carries what the run needs: its resolved config (seeds included), the world (``/world``,
so no layout file is read), and, for the record, package versions, the git commit and the low
level's SHA-256. The new run is built through :mod:`ink.build` and its messages are compared one
by one with the recorded ones, wall-clock fields (planning and episode seconds) aside. Grid runs
are identical; continuous runs are identical on the same machine and versions, otherwise the
report names the first divergence and what differs (versions, commit, checkpoint).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import msgspec

from ink.build import build
from replay.rebuild import check_plugin, load

WALL_CLOCK = ("seconds",)  # fields that measure time, not behaviour


@dataclass
class Report:
    trace: str
    old: int  # messages recorded
    new: int  # messages of the re-execution
    # the first divergence: index, step, channel, field (its path in the message), recorded_value,
    # new_value, and both whole messages (recorded, new)
    first: dict[str, Any] | None
    differences: list[str] = field(default_factory=list)  # versions, commit, checkpoint that differ
    #: why the trace holds only a prefix of its run (cut by a kill, or a chunk failing its CRC), or ""
    cut: str = ""
    warnings: list[str] = field(default_factory=list)  # the trace's own warnings (cut, corrupt, dropped)

    @property
    def identical(self) -> bool:
        """The recorded stream equals the re-run's (a cut trace: its recorded prefix does)."""
        return self.first is None and (self.old == self.new or bool(self.cut) and self.new >= self.old)

    def text(self) -> str:
        lines = [f"reproduce {self.trace}: {self.old} messages recorded, {self.new} re-executed"]
        if self.cut and self.first is None and self.new >= self.old:
            lines.append(f"  the trace is cut ({self.cut}): its {self.old} recorded messages are identical to the "
                         f"re-run's first {self.old} (wall-clock seconds aside); the cut lost at least "
                         f"{self.new - self.old} more, the rest of the goal it cut (the re-run stopped at that goal's end)")
        elif self.identical:
            lines.append("  identical (wall-clock seconds aside)")
        elif self.first is not None:
            f = self.first
            lines.append(f"  first divergence at message {f['index']} (step {f['step']}, {f['channel']}), "
                         f"field {f['field']}:")
            lines.append(f"    recorded: {_short(f['recorded_value'])}")
            lines.append(f"    new:      {_short(f['new_value'])}")
        else:
            lines.append("  the shorter stream is a prefix of the longer one")
        lines += [f"  {d}" for d in self.differences] or ["  same versions, commit and checkpoint"]
        return "\n".join(lines)


def _short(value: Any, limit: int = 200) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + f"... ({len(text)} characters)"


def first_difference(a: Any, b: Any, path: str = "") -> tuple[str, Any, Any] | None:
    """The first place where two plain values (dicts, lists or tuples, scalars) differ: its path in the
    message (``states[3]``, ``events[0].kind``) and both values there; None where they are equal.
    A list that is a prefix of the other differs at its length (``states.length``)."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in list(a) + [k for k in b if k not in a]:
            if k not in a or k not in b:
                return (f"{path}.{k}" if path else k, a.get(k, "(absent)"), b.get(k, "(absent)"))
            got = first_difference(a[k], b[k], f"{path}.{k}" if path else k)
            if got is not None:
                return got
        return None
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        for i, (x, y) in enumerate(zip(a, b)):
            got = first_difference(x, y, f"{path}[{i}]")
            if got is not None:
                return got
        return None if len(a) == len(b) else (f"{path}.length", len(a), len(b))
    return None if a == b and type(a) is type(b) else (path or "(value)", a, b)


def _plain(msg: Any) -> dict[str, Any]:
    d = msgspec.to_builtins(msg)
    for k in WALL_CLOCK:
        d.pop(k, None)
    return d


class _PrefixCovered(BaseException):
    """The re-run of a cut trace has covered the recorded prefix and the goal it cut: stop it (not an
    ``Exception``, so the agent loop does not record it as the goal's error)."""


def reproduce(path: str | Path, trace_out: str | Path | None = None) -> Report:
    """Re-execute the run of the trace at ``path`` and compare the streams. A cut trace (killed,
    or read up to a chunk that fails its CRC) is compared over what it holds: the re-run stops at
    the end of the goal the cut went through instead of running the whole configured run."""
    from ink.record import execute, record
    from ink.trace import EpisodeMsg

    rec = load(path)
    check_plugin(rec)  # the planner that made it, or which distribution to install
    old = [r.message for r in rec.trace.records]
    new: list[Any] = []
    cut = rec.trace.error if rec.trace.truncated else ""

    def sink(msg: Any) -> None:
        new.append(msg)
        if cut and len(new) >= len(old) and isinstance(msg, EpisodeMsg) and msg.outcome != "running":
            raise _PrefixCovered

    run = None
    try:
        if trace_out is not None:
            run, _ = record(rec.config, Path(trace_out), sink, rec.layout)
        else:
            run = build(rec.config, rec.layout)
            execute(run, sink)
    except _PrefixCovered:
        pass
    if run is None:  # stopped inside record(): the factory gives the same run again, for its checkpoint
        run = build(rec.config, rec.layout)
    first = None
    for i, (a, b) in enumerate(zip(old, new)):
        diff = ("channel", a.channel, b.channel) if type(a) is not type(b) else first_difference(_plain(a), _plain(b))
        if diff is not None:
            first = {"index": i, "step": a.step, "channel": a.channel, "field": diff[0], "recorded_value": diff[1],
                     "new_value": diff[2], "recorded": _plain(a), "new": _plain(b)}
            break
    dropped = [f"options no longer in this InK, replayed without: {', '.join(rec.dropped)}"] if rec.dropped else []
    return Report(str(path), len(old), len(new), first, dropped + _differences(rec.trace.metadata, rec.config, run),
                  cut, rec.warnings())


def _differences(meta: dict[str, dict[str, str]], config: Any, run: Any) -> list[str]:
    """What differs between the recorded run's environment and this one's: versions, commit, checkpoint."""
    from ink.record import run_metadata, sha256
    from ink.versions import changes, machine_change

    out = [c.line() for c in changes(meta.get("versions", {}))]
    cpu = machine_change(meta.get("machine", {}))
    if cpu:
        out.append(cpu)
    now = run_metadata(config)
    old_git, new_git = meta.get("git", {}), now["git"]
    if old_git.get("commit") != new_git.get("commit"):
        out.append(f"git commit differs: recorded {old_git.get('commit')}, now {new_git.get('commit')}")
    recorded_sha = meta.get("lowlevel", {}).get("sha256")
    if run.checkpoint is not None and recorded_sha != sha256(run.checkpoint):
        out.append(f"low-level checkpoint differs: {run.checkpoint} recorded sha256 {recorded_sha}, now {sha256(run.checkpoint)}")
    return out
