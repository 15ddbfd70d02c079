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
from replay.rebuild import load

WALL_CLOCK = ("seconds",)  # fields that measure time, not behaviour


@dataclass
class Report:
    trace: str
    old: int  # messages recorded
    new: int  # messages of the re-execution
    first: dict[str, Any] | None  # the first divergence: index, step, channel, recorded, new
    differences: list[str] = field(default_factory=list)  # versions, commit, checkpoint that differ

    @property
    def identical(self) -> bool:
        return self.first is None and self.old == self.new

    def text(self) -> str:
        lines = [f"reproduce {self.trace}: {self.old} messages recorded, {self.new} re-executed"]
        if self.identical:
            lines.append("  identical (wall-clock seconds aside)")
        elif self.first is not None:
            f = self.first
            lines.append(f"  first divergence at message {f['index']} (step {f['step']}, {f['channel']}):")
            lines.append(f"    recorded: {f['recorded']}")
            lines.append(f"    new:      {f['new']}")
        else:
            lines.append("  the shorter stream is a prefix of the longer one")
        lines += [f"  differs: {d}" for d in self.differences] or ["  same versions, commit and checkpoint"]
        return "\n".join(lines)


def _plain(msg: Any) -> dict[str, Any]:
    d = msgspec.to_builtins(msg)
    for k in WALL_CLOCK:
        d.pop(k, None)
    return d


def reproduce(path: str | Path, trace_out: str | Path | None = None) -> Report:
    from ink.run import execute, record

    rec = load(path)
    new: list[Any] = []
    if trace_out is not None:
        run, _ = record(rec.config, Path(trace_out), new.append, rec.layout)
    else:
        run = build(rec.config, rec.layout)
        execute(run, new.append)
    old = [r.message for r in rec.trace.records]
    first = None
    for i, (a, b) in enumerate(zip(old, new)):
        if type(a) is not type(b) or _plain(a) != _plain(b):
            first = {"index": i, "step": a.step, "channel": a.channel, "recorded": _plain(a), "new": _plain(b)}
            break
    return Report(str(path), len(old), len(new), first, _differences(rec.trace.metadata, rec.config, run))


def _differences(meta: dict[str, dict[str, str]], config: Any, run: Any) -> list[str]:
    """What differs between the recorded run's environment and this one's: versions, commit, checkpoint."""
    from ink.run import run_metadata, sha256

    now = run_metadata(config)
    out = []
    old_v, new_v = meta.get("versions", {}), now["versions"]
    for k in sorted(set(old_v) | set(new_v)):
        if old_v.get(k) != new_v.get(k):
            out.append(f"version of {k}: recorded {old_v.get(k)}, now {new_v.get(k)}")
    old_git, new_git = meta.get("git", {}), now["git"]
    if old_git.get("commit") != new_git.get("commit"):
        out.append(f"git commit: recorded {old_git.get('commit')}, now {new_git.get('commit')}")
    recorded_sha = meta.get("lowlevel", {}).get("sha256")
    if run.checkpoint is not None and recorded_sha != sha256(run.checkpoint):
        out.append(f"low-level checkpoint {run.checkpoint}: recorded sha256 {recorded_sha}, now {sha256(run.checkpoint)}")
    return out
