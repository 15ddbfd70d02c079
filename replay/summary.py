"""A one-screen summary of a trace: channels, message counts, episodes (outcome, steps)."""

from __future__ import annotations

from ink.loop.outcome import Outcome
from ink.record import INTERRUPTED_META
from ink.trace import EpisodeMsg, Trace


def summarize(trace: Trace, path: str = "") -> str:
    lines = [f"trace {path}" + ("  [TRUNCATED: recovered what precedes the break]" if trace.truncated else "")]
    if trace.truncated:
        lines.append(f"  reader stopped at: {trace.error}")
    git = trace.metadata.get("git", {})
    if git:
        lines.append(f"  git commit {git.get('commit', '?')}{' (dirty)' if git.get('dirty') == 'True' else ''}")
    stopped = trace.metadata.get(INTERRUPTED_META)
    if stopped:
        lines.append(f"  interrupted by {stopped.get('signal')} {stopped.get('when', '')}: the run never began")
    world = trace.on("/world")
    if world:
        w = world[0]
        lines.append(f"  world: {w.env} {w.layout_name!r}, {len(w.walls[0])}x{len(w.walls)} knowledge cells, "
                     f"start {tuple(w.start)}, goal {tuple(w.goal)}")
    lines.append("  channels:")
    for ch, n in sorted(trace.counts().items()):
        lines.append(f"    {ch:<24} {n:>7} messages")
    episodes = [m for m in trace.on("/episode") if isinstance(m, EpisodeMsg) and m.outcome != Outcome.RUNNING]
    started = [m for m in trace.on("/episode") if isinstance(m, EpisodeMsg) and m.outcome == Outcome.RUNNING]
    lines.append(f"  episodes: {len(episodes)} finished of {len(started)} started")
    for m in episodes:
        lines.append(f"    goal {m.goal_index}: {tuple(m.start)} -> {tuple(m.goal)}  outcome={m.outcome}  "
                     f"steps={m.steps}  samples={m.samples}  seconds={m.seconds:.3f}")
    if len(started) > len(episodes):
        lines.append("    (an episode has no end record: the run was interrupted or crashed)")
    return "\n".join(lines)
