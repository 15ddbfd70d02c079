"""A one-screen summary of a trace (channels, message counts, episodes: outcome, steps), and of a
corpus of them: one line per trace and the totals (``python -m replay DIR``)."""

from __future__ import annotations

from typing import Any

from ink.loop.outcome import Outcome
from ink.record import INTERRUPTED_META
from ink.trace import EpisodeMsg, Trace
from replay.repair import REPAIRED_META


def summarize(trace: Trace, path: str = "") -> str:
    lines = [f"trace {path}" + ("  [TRUNCATED: recovered what precedes the break]" if trace.truncated else "")]
    if trace.truncated:
        lines.append(f"  reader stopped at: {trace.error}")
    git = trace.metadata.get("git", {})
    if git:
        lines.append(f"  git commit {git.get('commit', '?')}{' (dirty)' if git.get('dirty') == 'True' else ''}")
    repaired = trace.metadata.get(REPAIRED_META)
    if repaired:
        lines.append(f"  repaired (python -m replay repair) from {repaired.get('from')}: {repaired.get('messages')} messages "
                     f"recovered ({repaired.get('reason')})")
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
    lines += falls(trace)
    return "\n".join(lines)


def falls(trace: Trace) -> list[str]:
    """A line per fall of the body and its righting (the monitor's ``fell`` / ``righted``), if any."""
    from ink.trace.messages import Event, Subgoal

    seen = [(m.step + 1 + e.at, e) for m in trace.on("/subgoal") if isinstance(m, Subgoal)
            for e in m.events if e.kind in (Event.FELL, Event.RIGHTED)]
    if not seen:
        return []
    n = sum(e.kind == Event.FELL for _, e in seen)
    out = [f"  falls: {n}, righted: {len(seen) - n}"]
    out += [f"    step {step}: {e.kind} at {tuple(e.cell)}" for step, e in seen]
    return out


# -- over a corpus ------------------------------------------------------------------------------


def summary_task(item: dict[str, Any]) -> dict[str, Any]:
    """One trace's row of a corpus summary, as :mod:`replay.shards` runs it (``item``: its ``path``)."""
    from omegaconf import OmegaConf

    from ink.trace import TraceError, read_trace

    from ink.trace.checks import check_trace, literal_config

    try:
        trace = read_trace(item["path"])
        check_trace(trace)
        conf = OmegaConf.create(literal_config(trace.metadata.get("config", {}).get("yaml", "{}"), item["path"])
                                if not trace.metadata_damaged else {})
    except TraceError as exc:
        return {"path": item["path"], "error": str(exc)}
    world = trace.on("/world")
    ends = [m for m in trace.on("/episode") if m.outcome != Outcome.RUNNING]
    return {"path": item["path"], "env": world[0].env if world else str(OmegaConf.select(conf, "env.name", default="?")),
            "layout": world[0].layout_name if world else "?",
            "planner": str(OmegaConf.select(conf, "planner.name", default="?")),
            "seed": OmegaConf.select(conf, "seed", default=None),
            "started": sum(m.outcome == Outcome.RUNNING for m in trace.on("/episode")), "finished": len(ends),
            "reached": sum(m.outcome == Outcome.REACHED for m in ends), "steps": sum(m.steps for m in ends),
            "samples": sum(m.samples for m in ends), "warning": trace.warning.splitlines()[0] if trace.warning else ""}


def corpus_summary(rows: list[dict[str, Any]], names: list[str]) -> str:
    """A sweep at a glance: one line per trace (its short name, env, layout, planner, seed, goals
    reached of those started, steps, samples; '!' where it is cut or corrupt), then the totals."""
    good = [r for r in rows if "error" not in r]
    w = max([5] + [len(n) for n in names])
    head = f"{'trace':<{w}} {'env':<9} {'layout':<12} {'planner':<10} {'seed':>5} {'reached':>9} {'steps':>7} {'samples':>9}"
    lines = [head, "-" * len(head)]
    for r, n in zip(rows, names):
        if "error" in r:
            lines.append(f"{n:<{w}} UNREADABLE: {r['error']}")
            continue
        seed = "-" if r["seed"] is None else str(r["seed"])
        lines.append(f"{n:<{w}} {r['env'][:9]:<9} {r['layout'][:12]:<12} {r['planner'][:10]:<10} {seed:>5} "
                     f"{str(r['reached']) + '/' + str(r['started']):>9} {r['steps']:>7} {r['samples']:>9}"
                     + ("  ! " + r["warning"] if r["warning"] else ""))
    goals = sum(r["started"] for r in good)
    reached = sum(r["reached"] for r in good)
    finished = sum(r["finished"] for r in good)
    samples = sum(r["samples"] for r in good)
    lines.append("-" * len(head))
    lines.append(f"{len(rows)} traces ({len(rows) - len(good)} unreadable, {sum(bool(r['warning']) for r in good)} cut or "
                 f"corrupt): {reached} of {goals} goals reached ({finished} finished); {sum(r['steps'] for r in good)} "
                 f"steps, {samples} samples" + (f" ({samples / finished:.1f} per finished goal)" if finished else ""))
    groups: dict[tuple, list[dict]] = {}
    for r in good:
        groups.setdefault((r["env"], r["layout"], r["planner"]), []).append(r)
    if len(groups) > 1:
        for (env, layout, planner), rs in sorted(groups.items()):
            g, fin = sum(r["started"] for r in rs), sum(r["finished"] for r in rs)
            lines.append(f"  {env} {layout} {planner}: {len(rs)} traces, {sum(r['reached'] for r in rs)} of {g} goals "
                         f"reached, {sum(r['samples'] for r in rs) / fin if fin else 0:.1f} samples per finished goal")
    return "\n".join(lines)
