"""Offline re-evaluation of planners on recorded runs (``python -m replay compare``).

- **recorded**: what the run did (outcome, steps, samples, bumps per goal).
- **open loop**: at every recorded decision, each candidate planner gets the knowledge map, cell
  and goal the recorded planner had (the map rebuilt from the trace; incremental planners receive
  the same updates in the same order) and its choice is compared with the recorded one:
  agreement, first divergence, planning seconds, its expected-cost estimate.
- **closed loop**: each candidate drives a re-simulation of each recorded goal from its recorded
  start and initial knowledge, in the recorded world (``/world``): the grid env on grid traces,
  the maze's symbolic abstraction (high-level steps and bumps) on continuous ones, or with
  ``lowlevel=True`` the real env and the run's low level (samples). On grid traces whose planner
  used a prior belief set, rows carry C*, the exact optimum over that set, where it is computable.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ink.loop.agent import Agent
from ink.loop.outcome import Outcome
from ink.lowlevel.monitor import Event
from ink.planners.base import NoPathError
from ink.trace import Subgoal
from replay.rebuild import Recorded, make_planner_for

MODES = ("open_loop", "closed_loop")


@dataclass
class Row:
    trace: str
    world: str
    goal_index: int | None  # None on an error row
    planner: str
    mode: str  # recorded | open_loop | closed_loop
    decisions: int | None = None
    agreement: float | None = None  # 0..1
    first_divergence: dict | None = None  # step, cell, recorded, candidate
    seconds_per_decision: float | None = None
    expected_cost_mean: float | None = None
    outcome: str | None = None
    steps: int | None = None
    samples: int | None = None  # env steps; None on the symbolic abstraction of a continuous run
    bumps: int | None = None
    cstar: float | None = None  # the exact optimum over the run's prior belief set (grid traces)
    error: str | None = None  # the candidate failed on this trace in this mode: the error's line


def bumps(steps: list[Any]) -> int:
    """Bumps reported in these ``/subgoal`` records (other messages are skipped)."""
    return sum(e.kind == Event.BUMP for m in steps if isinstance(m, Subgoal) for e in m.events)


def recorded_rows(rec: Recorded) -> list[Row]:
    rows = []
    for ep in rec.finished:
        end = ep.end
        rows.append(Row(rec.path, rec.world.layout_name, ep.goal_index, rec.planner_name, "recorded",
                        outcome=end.outcome, steps=end.steps, samples=end.samples, bumps=bumps(ep.decisions)))
    return rows


def open_loop(rec: Recorded, name: str, overrides: list[str]) -> list[Row]:
    planner = make_planner_for(rec, name, overrides, tuple(rec.world.start), tuple(rec.world.goal))
    per: dict[int, dict[str, Any]] = {}
    current = None
    for ep, d, knowledge in rec.maps_at_decisions():
        if not ep.finished:
            continue
        if ep is not current:
            current = ep
            planner.reset(knowledge, ep.start, ep.goal)
            per[ep.goal_index] = {"n": 0, "agree": 0, "first": None, "seconds": 0.0, "costs": []}
        acc = per[ep.goal_index]
        t0 = time.perf_counter()
        try:
            choice = planner.decide(knowledge, tuple(d.from_cell))
            cell, cost = list(choice.subgoal), choice.expected_cost
        except NoPathError:
            cell, cost = None, None
        acc["seconds"] += time.perf_counter() - t0
        acc["n"] += 1
        if cost is not None:
            acc["costs"].append(cost)
        if cell == d.cell:
            acc["agree"] += 1
        elif acc["first"] is None:
            acc["first"] = {"step": d.step, "index": d.index, "cell": d.from_cell, "recorded": d.cell, "candidate": cell}
    return [Row(rec.path, rec.world.layout_name, g, name, "open_loop", a["n"], a["agree"] / a["n"] if a["n"] else None,
                a["first"], a["seconds"] / a["n"] if a["n"] else None,
                float(np.mean(a["costs"])) if a["costs"] else None) for g, a in per.items()]


def closed_loop(rec: Recorded, name: str, overrides: list[str], lowlevel: bool = False,
                paths: dict | None = None) -> list[Row]:
    """``paths`` (if given) collects each run's cells per (planner, goal index), for the view."""
    planner = make_planner_for(rec, name, overrides, tuple(rec.world.start), tuple(rec.world.goal))
    env, ll, step_cap, continuous, seed = _sim(rec, lowlevel)
    cstar = _cstar(rec)
    rows = []
    for ep in rec.finished:
        msgs: list[Any] = []
        agent = Agent(env, planner, ll, ep.initial.copy(), msgs.append, step_cap)
        # each goal from its recorded start; the first reset seeds the env as the run did
        obs, _ = env.reset(seed=seed if ep is rec.episodes[0] else None, options={"start": ep.start, "goal": ep.goal})
        _, r = agent.run_goal(obs, ep.goal, ep.goal_index)
        rows.append(Row(rec.path, rec.world.layout_name, ep.goal_index, name, "closed_loop", outcome=r.outcome,
                        steps=r.steps, samples=r.samples if (lowlevel or not continuous) else None, bumps=bumps(msgs),
                        cstar=cstar))
        if paths is not None:
            paths[(name, ep.goal_index)] = r.path
    return rows


def _sim(rec: Recorded, lowlevel: bool) -> tuple[Any, Any, int | None, bool, int | None]:
    """The env to re-simulate in (the recorded world's grid, or the real env with a fresh low
    level seeded as the run's), its low level, the step cap, whether the run was continuous, and
    the env seed."""
    from ink.build import build
    from ink.envs.gridworld import GridEnv
    from ink.lowlevel.discrete import DiscreteMove

    continuous = rec.world.env != "grid"
    step_cap = rec.config.get("step_cap")
    if lowlevel and continuous:
        run = build(rec.config, rec.layout)
        return run.env, run.lowlevel, step_cap, True, run.seeds.env
    grid = GridEnv(rec.true_walls, tuple(rec.world.start), tuple(rec.world.goal))
    return grid, DiscreteMove(), step_cap, continuous, None


def _cstar(rec: Recorded) -> float | None:
    """C* over the run's prior belief set (grid traces whose planner had one), if the solver finishes."""
    belief = rec.config.planner.get("belief")
    if rec.world.env != "grid" or not belief:
        return None
    from ink.core.belief import named_belief
    from ink.planners.exact import BudgetExceeded, ExactSolver

    b = named_belief(str(belief), rec.shape, tuple(rec.world.start), tuple(rec.world.goal))
    try:
        return float(ExactSolver(b, tuple(rec.world.goal), node_budget=200_000).value(tuple(rec.world.start)))
    except BudgetExceeded:
        return None


def compare(records: list[Recorded], planners: list[str], overrides: dict[str, list[str]], modes=MODES,
            lowlevel: bool = False, progress: bool = True, paths: dict | None = None) -> list[Row]:
    rows: list[Row] = []
    jobs = [(rec, p, m) for rec in records for p in planners for m in modes]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), desc="replay compare", unit="run", leave=False)
    for rec in records:
        rows += recorded_rows(rec)
    for rec, p, mode in jobs:
        try:
            if mode == "open_loop":
                rows += open_loop(rec, p, overrides.get(p, []))
            else:
                rows += closed_loop(rec, p, overrides.get(p, []), lowlevel,
                                    None if paths is None else paths.setdefault(rec.path, {}))
        except Exception as exc:  # noqa: BLE001 - one candidate's failure is its row; the others go on
            rows.append(Row(rec.path, rec.world.layout_name, None, p, mode, error=error_line(exc)))
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return rows


def error_line(exc: BaseException) -> str:
    """An exception in one line: its type and the first line of its message."""
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


def errors(rows: list[Row]) -> list[Row]:
    return [r for r in rows if r.error is not None]


def aggregate(rows: list[Row]) -> list[dict[str, Any]]:
    """One line per (world, planner, mode): means over traces and goals (error rows aside)."""
    groups: dict[tuple[str, str, str], list[Row]] = {}
    for r in rows:
        if r.error is not None:
            continue
        groups.setdefault((r.world, r.planner, r.mode), []).append(r)
    out = []
    for (world, planner, mode), rs in groups.items():
        def mean(key: str) -> float | None:
            vals = [getattr(r, key) for r in rs if getattr(r, key) is not None]
            return float(np.mean(vals)) if vals else None
        reached = sum(r.outcome == Outcome.REACHED for r in rs) if mode != "open_loop" else None
        out.append({"world": world, "planner": planner, "mode": mode, "goals": len(rs), "reached": reached,
                    "agreement": mean("agreement"), "seconds_per_decision": mean("seconds_per_decision"),
                    "steps": mean("steps"), "samples": mean("samples"), "bumps": mean("bumps"), "cstar": mean("cstar"),
                    "diverged": sum(r.first_divergence is not None for r in rs) if mode == "open_loop" else None})
    return out


def format_table(rows: list[Row]) -> str:
    def f(v: Any, fmt: str) -> str:
        return "-" if v is None else format(v, fmt)

    head = (f"{'world':<12} {'planner':<8} {'mode':<11} {'goals':>5} {'reached':>7} {'agree':>6} {'s/decision':>10} "
            f"{'steps':>8} {'samples':>8} {'bumps':>6} {'C*':>7}")
    lines = [head, "-" * len(head)]
    for a in aggregate(rows):
        lines.append(f"{a['world'][:12]:<12} {a['planner']:<8} {a['mode']:<11} {a['goals']:>5} {f(a['reached'], 'd'):>7} "
                     f"{f(a['agreement'], '.3f'):>6} {f(a['seconds_per_decision'], '.5f'):>10} {f(a['steps'], '.2f'):>8} "
                     f"{f(a['samples'], '.1f'):>8} {f(a['bumps'], '.2f'):>6} {f(a['cstar'], '.3f'):>7}")
    for r in errors(rows):
        lines.append(f"{r.world[:12]:<12} {r.planner:<8} {r.mode:<11} FAILED on {r.trace}: {r.error}")
    return "\n".join(lines)


def plot(rows: list[Row], path: str) -> None:
    """Agreement (open loop) and steps (recorded vs closed loop) per planner, one bar each."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    agg = aggregate(rows)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.8))
    ol = [a for a in agg if a["mode"] == "open_loop"]
    a1.bar([f"{a['planner']}\n{a['world']}" for a in ol], [a["agreement"] or 0 for a in ol], color="tab:blue")
    a1.set_ylim(0, 1.05)
    a1.set_ylabel("agreement with the recorded decisions")
    a1.set_title("open loop")
    cl = [a for a in agg if a["mode"] in ("recorded", "closed_loop")]
    colors = ["tab:gray" if a["mode"] == "recorded" else "tab:orange" for a in cl]
    a2.bar([f"{a['planner']}\n{a['world']}\n{'rec' if a['mode'] == 'recorded' else 'sim'}" for a in cl],
           [a["steps"] or 0 for a in cl], color=colors)
    for i, a in enumerate(cl):
        if a["cstar"] is not None:
            a2.hlines(a["cstar"], i - 0.4, i + 0.4, colors="k", linestyles="dashed")
    a2.set_ylabel("high-level steps per goal (dashed: C*)")
    a2.set_title("recorded (grey) and closed loop (orange)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def rows_json(rows: list[Row]) -> list[dict[str, Any]]:
    return [asdict(r) for r in rows]


__all__ = ["MODES", "Row", "aggregate", "closed_loop", "compare", "error_line", "errors", "format_table", "open_loop", "plot",
           "recorded_rows", "rows_json"]
