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
  used a prior belief set, rows carry C*, the exact optimum's expected steps over that set (an
  average over its worlds: one world's run can take fewer), where it is computable.

The report groups rows by (env, layout, recorded planner, the sweep's other varying options,
candidate, mode): seeds are the replicates. Agreement is counted over decisions. For each
candidate against the recorded planner, :func:`paired` gives the paired difference in steps and
samples over the same goals, with a 95% bootstrap interval. The fields of ``--out``'s rows are
documented in docs/replay.md and kept stable.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from omegaconf import OmegaConf

from ink.loop.agent import Agent
from ink.loop.outcome import Outcome
from ink.lowlevel.monitor import Event
from ink.planners.base import NoPathError
from ink.trace import Subgoal
from replay.rebuild import Recorded, make_planner_for

MODES = ("open_loop", "closed_loop")
#: options that differ between runs without being an experiment's setting
NOT_OPTIONS = ("logs_dir", "trace_name", "rrd")
METRICS = ("steps", "samples")  # the paired metrics


@dataclass
class Row:
    """One goal of one trace, for one planner in one mode (``--out`` holds a list of these; fields:
    docs/replay.md)."""

    trace: str
    world: str  # the layout's name
    goal_index: int | None  # None on an error row
    planner: str  # the candidate (the recorded planner on a recorded row)
    mode: str  # recorded | open_loop | closed_loop
    decisions: int | None = None  # open loop: recorded decisions re-decided
    agreement: float | None = None  # 0..1, agreed / decisions
    first_divergence: dict | None = None  # step, index, cell, recorded, candidate
    seconds_per_decision: float | None = None
    expected_cost_mean: float | None = None
    outcome: str | None = None
    steps: int | None = None
    samples: int | None = None  # env steps; None on the symbolic abstraction of a continuous run
    bumps: int | None = None
    cstar: float | None = None  # the exact optimum's expected steps over the run's prior (grid traces)
    error: str | None = None  # the candidate failed on this trace in this mode: the error's line
    env: str = ""  # grid, pointenv, pointmaze, antmaze
    recorded_planner: str = ""  # the planner that made the trace
    agreed: int | None = None  # open loop: decisions where the candidate chose the recorded subgoal
    options: dict[str, Any] = field(default_factory=dict)  # the options that vary over the compared traces
    bump_cells: list | None = None  # closed loop: the cells it bumped into, in order
    candidate_options: list[str] = field(default_factory=list)  # the --set overrides the candidate ran with


def _row(rec: Recorded, options: dict[str, Any], goal_index: int | None, planner: str, mode: str, **values: Any) -> Row:
    return Row(rec.path, rec.world.layout_name, goal_index, planner, mode, env=rec.world.env,
               recorded_planner=rec.planner_name, options=options, **values)


def bump_cells(steps: list[Any]) -> list[list[int]]:
    """The cells of the bumps reported in these ``/subgoal`` records (other messages skipped)."""
    return [list(e.cell) for m in steps if isinstance(m, Subgoal) for e in m.events if e.kind == Event.BUMP]


def bumps(steps: list[Any]) -> int:
    """Bumps reported in these ``/subgoal`` records (other messages are skipped)."""
    return len(bump_cells(steps))


def _flat(node: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(node, dict):
        out: dict[str, Any] = {}
        for k, v in node.items():
            out.update(_flat(v, f"{prefix}{k}."))
        return out
    return {prefix[:-1]: node}


def varying_options(records: list[Recorded]) -> list[dict[str, Any]]:
    """For each record, the options (dotted keys) whose values differ between the records: a
    sweep's overrides (``seed``, ``planner.name``, ``env.layout``, ...), read from the configs the
    traces recorded. A group's own keys (``planner.iterations``) count only among the records of
    the same option of that group (``planner.name``): BWTS's keys are not a D* run's setting."""
    flats = [_flat(OmegaConf.to_container(r.config, resolve=True)) for r in records]
    keys = sorted({k for f in flats for k in f if not k.startswith(NOT_OPTIONS)})

    def peers(f: dict[str, Any], key: str) -> list[dict[str, Any]]:
        group = key.split(".")[0]
        if group in ("planner", "env", "lowlevel") and key != f"{group}.name":
            return [g for g in flats if g.get(f"{group}.name") == f.get(f"{group}.name")]
        return flats

    out = []
    for f in flats:
        out.append({k: f.get(k) for k in keys if k in f
                    and len({json.dumps(g.get(k), sort_keys=True) for g in peers(f, k)}) > 1})
    return out


def recorded_rows(rec: Recorded, options: dict[str, Any] | None = None) -> list[Row]:
    return [_row(rec, options or {}, ep.goal_index, rec.planner_name, "recorded", outcome=ep.end.outcome,
                 steps=ep.end.steps, samples=ep.end.samples, bumps=bumps(ep.decisions), bump_cells=bump_cells(ep.decisions))
            for ep in rec.finished]


def open_loop(rec: Recorded, name: str, overrides: list[str], options: dict[str, Any] | None = None) -> list[Row]:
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
    return [_row(rec, options or {}, g, name, "open_loop", decisions=a["n"],
                 agreement=a["agree"] / a["n"] if a["n"] else None, first_divergence=a["first"],
                 seconds_per_decision=a["seconds"] / a["n"] if a["n"] else None,
                 expected_cost_mean=float(np.mean(a["costs"])) if a["costs"] else None, agreed=a["agree"],
                 candidate_options=list(overrides))
            for g, a in per.items()]


def closed_loop(rec: Recorded, name: str, overrides: list[str], lowlevel: bool = False,
                paths: dict | None = None, options: dict[str, Any] | None = None) -> list[Row]:
    """``paths`` (if given) collects each run's cells and bump cells per (planner, goal index), for the view."""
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
        cells = bump_cells(msgs)
        rows.append(_row(rec, options or {}, ep.goal_index, name, "closed_loop", outcome=r.outcome, steps=r.steps,
                         samples=r.samples if (lowlevel or not continuous) else None, bumps=len(cells), cstar=cstar,
                         bump_cells=cells, candidate_options=list(overrides)))
        if paths is not None:
            paths[(name, ep.goal_index)] = (r.path, cells)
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
    options = varying_options(records)
    jobs = [(i, p, m) for i in range(len(records)) for p in planners for m in modes]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), desc="replay compare", unit="run", leave=False)
    for rec, opts in zip(records, options):
        rows += recorded_rows(rec, opts)
    for i, p, mode in jobs:
        rec, opts = records[i], options[i]
        try:
            if mode == "open_loop":
                rows += open_loop(rec, p, overrides.get(p, []), opts)
            else:
                rows += closed_loop(rec, p, overrides.get(p, []), lowlevel,
                                    None if paths is None else paths.setdefault(rec.path, {}), opts)
        except Exception as exc:  # noqa: BLE001 - one candidate's failure is its row; the others go on
            rows.append(_row(rec, opts, None, p, mode, error=error_line(exc), candidate_options=list(overrides.get(p, []))))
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


def setting(r: Row) -> tuple[tuple[str, str], ...]:
    """The row's varying options other than the seed (the replicate): part of its group."""
    return tuple((k, json.dumps(v)) for k, v in sorted(r.options.items()) if k != "seed" and k != "planner.name")


def candidate(r: Row) -> str:
    """The candidate as the report names it: the planner, and the options it ran with, if any."""
    if not r.candidate_options:
        return r.planner
    return f"{r.planner}[{','.join(o.split('=', 1)[0].split('.')[-1] + '=' + o.split('=', 1)[1] for o in r.candidate_options)}]"


def group_of(r: Row) -> tuple:
    """A report line's key: env, layout, recorded planner, the setting, candidate (with its
    options), mode."""
    return (r.env, r.world, r.recorded_planner, setting(r), candidate(r), r.mode)


def aggregate(rows: list[Row]) -> list[dict[str, Any]]:
    """One line per group (:func:`group_of`): agreement over all its decisions, other figures
    means over its goals (error rows aside)."""
    groups: dict[tuple, list[Row]] = {}
    for r in rows:
        if r.error is None:
            groups.setdefault(group_of(r), []).append(r)
    out = []
    order = {"recorded": 0, "open_loop": 1, "closed_loop": 2}
    for (env, world, recorded, opts, planner, mode), rs in sorted(groups.items(), key=lambda kv: (
            kv[0][:4], kv[0][4] != kv[0][2], kv[0][4], order.get(kv[0][5], 3))):
        def mean(key: str) -> float | None:
            vals = [getattr(r, key) for r in rs if getattr(r, key) is not None]
            return float(np.mean(vals)) if vals else None
        decisions = sum(r.decisions or 0 for r in rs) if mode == "open_loop" else None
        agreed = sum(r.agreed or 0 for r in rs) if mode == "open_loop" else None
        out.append({"env": env, "world": world, "recorded_planner": recorded, "setting": {k: json.loads(v) for k, v in opts},
                    "planner": planner, "mode": mode, "traces": len({r.trace for r in rs}), "goals": len(rs),
                    "reached": sum(r.outcome == Outcome.REACHED for r in rs) if mode != "open_loop" else None,
                    "decisions": decisions, "agreement": agreed / decisions if decisions else None,
                    "seconds_per_decision": mean("seconds_per_decision"), "steps": mean("steps"),
                    "samples": mean("samples"), "bumps": mean("bumps"), "cstar": mean("cstar"),
                    "diverged": sum(r.first_divergence is not None for r in rs) if mode == "open_loop" else None})
    return out


def bootstrap_mean(values: np.ndarray, resamples: int = 10_000, seed: int = 0) -> tuple[float, float]:
    """A 95% percentile-bootstrap interval for the mean of ``values`` (seeded: the report is stable)."""
    rng = np.random.default_rng(seed)
    means = values[rng.integers(0, len(values), size=(resamples, len(values)))].mean(axis=1)
    return float(np.percentile(means, 2.5)), float(np.percentile(means, 97.5))


def bootstrap_ratio(cand: np.ndarray, rec: np.ndarray, resamples: int = 10_000, seed: int = 0) -> tuple[float, float]:
    """A 95% bootstrap interval for sum(cand) / sum(rec) - 1, resampling the pairs together."""
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(cand), size=(resamples, len(cand)))
    with np.errstate(divide="ignore", invalid="ignore"):
        ratios = cand[idx].sum(axis=1) / rec[idx].sum(axis=1) - 1.0
    ratios = ratios[np.isfinite(ratios)]
    return (float(np.percentile(ratios, 2.5)), float(np.percentile(ratios, 97.5))) if len(ratios) else (np.nan, np.nan)


def paired(rows: list[Row]) -> list[dict[str, Any]]:
    """Each closed-loop candidate other than the recorded planner as recorded (another planner, or it
    with other options) against the recorded run, goal by goal (the same
    trace and goal), per group and metric: the mean difference (candidate - recorded) with its 95%
    bootstrap interval, and the relative change of the total with its interval."""
    recorded = {(r.trace, r.goal_index): r for r in rows if r.mode == "recorded"}
    groups: dict[tuple, list[tuple[Row, Row]]] = {}
    for r in rows:
        if (r.mode == "closed_loop" and r.error is None and (r.planner != r.recorded_planner or r.candidate_options)
                and (r.trace, r.goal_index) in recorded):
            groups.setdefault(group_of(r), []).append((recorded[(r.trace, r.goal_index)], r))
    out = []
    for (env, world, rec_planner, opts, planner, _mode), pairs in groups.items():
        for metric in METRICS:
            both = [(getattr(a, metric), getattr(b, metric)) for a, b in pairs
                    if getattr(a, metric) is not None and getattr(b, metric) is not None]
            if len(both) < 2:
                continue
            rec_v, cand_v = (np.array(v, dtype=float) for v in zip(*both))
            diff = cand_v - rec_v
            total = rec_v.sum()
            out.append({"env": env, "world": world, "recorded_planner": rec_planner,
                        "setting": {k: json.loads(v) for k, v in opts}, "planner": planner, "metric": metric,
                        "pairs": len(both), "recorded": float(rec_v.mean()), "candidate": float(cand_v.mean()),
                        "difference": float(diff.mean()), "difference_ci": list(bootstrap_mean(diff)),
                        "relative": float(cand_v.sum() / total - 1.0) if total else None,
                        "relative_ci": list(bootstrap_ratio(cand_v, rec_v)) if total else None})
    return out


def _setting_text(setting: dict[str, Any]) -> str:
    return " ".join(f"{k}={v}" for k, v in setting.items())


def format_table(rows: list[Row]) -> str:
    def f(v: Any, fmt: str) -> str:
        return "-" if v is None else format(v, fmt)

    agg = aggregate(rows)
    show_setting = any(a["setting"] for a in agg)
    pw = max([9] + [len(a["planner"]) for a in agg])
    head = (f"{'env':<9} {'world':<11} {'recorded':<9} " + (f"{'setting':<18} " if show_setting else "")
            + f"{'planner':<{pw}} {'mode':<11} {'goals':>5} {'reached':>7} {'decisions':>9} {'agree':>6} {'s/decision':>10} "
            f"{'steps':>8} {'samples':>8} {'bumps':>6} {'C*':>7}")
    lines = [head, "-" * len(head)]
    for a in agg:
        setting = f"{_setting_text(a['setting'])[:18]:<18} " if show_setting else ""
        lines.append(f"{a['env'][:9]:<9} {a['world'][:11]:<11} {a['recorded_planner'][:9]:<9} {setting}{a['planner']:<{pw}} "
                     f"{a['mode']:<11} {a['goals']:>5} {f(a['reached'], 'd'):>7} {f(a['decisions'], 'd'):>9} "
                     f"{f(a['agreement'], '.3f'):>6} {f(a['seconds_per_decision'], '.5f'):>10} {f(a['steps'], '.2f'):>8} "
                     f"{f(a['samples'], '.1f'):>8} {f(a['bumps'], '.2f'):>6} {f(a['cstar'], '.3f'):>7}")
    for r in errors(rows):
        lines.append(f"{r.env[:9]:<9} {r.world[:11]:<11} {r.recorded_planner[:9]:<9} {candidate(r):<{pw}} {r.mode:<11} "
                     f"FAILED on {r.trace}: {r.error}")
    return "\n".join(lines)


def format_paired(rows: list[Row]) -> list[str]:
    """One line per candidate, group and metric: 'bwts vs recorded dstar ...: samples -12.0% [-16.0%, -8.0%]'."""
    lines = []
    for p in paired(rows):
        where = f"{p['env']} {p['world']}" + (f" {_setting_text(p['setting'])}" if p["setting"] else "")
        rel = ""
        if p["relative"] is not None:
            lo, hi = p["relative_ci"]
            rel = f"{100 * p['relative']:+.1f}% [{100 * lo:+.1f}%, {100 * hi:+.1f}%] of the total, "
        lo, hi = p["difference_ci"]
        lines.append(f"{p['planner']} vs recorded {p['recorded_planner']} ({where}, {p['pairs']} goals paired): "
                     f"{p['metric']} {rel}mean difference {p['difference']:+.2f} [{lo:+.2f}, {hi:+.2f}] "
                     f"({p['candidate']:.1f} vs {p['recorded']:.1f}; 95% bootstrap intervals)")
    return lines


def divergence_lines(rows: list[Row]) -> list[str]:
    """Every open-loop row's first divergence, one line each."""
    out = []
    for r in rows:
        if r.mode == "open_loop" and r.first_divergence is not None:
            d = r.first_divergence
            out.append(f"  {r.trace} goal {r.goal_index}: {candidate(r)} first diverges at step {d['step']} "
                       f"(decision {d['index']}) from {tuple(d['cell'])}: recorded {tuple(d['recorded'])}, "
                       f"{candidate(r)} {tuple(d['candidate']) if d['candidate'] else 'no path'}")
    return out


def plot(rows: list[Row], path: str) -> None:
    """One panel per metric (agreement, steps, samples, bumps): a bar per group with its 95%
    interval (steps, samples, bumps: t over goals; agreement: over decisions, bootstrapped over
    goals), recorded bars grey; dashed: C*."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy import stats

    groups: dict[tuple, list[Row]] = {}
    for r in rows:
        if r.error is None:
            groups.setdefault(group_of(r), []).append(r)
    keys = [(a["env"], a["world"], a["recorded_planner"], tuple((k, json.dumps(v)) for k, v in a["setting"].items()),
             a["planner"], a["mode"]) for a in aggregate(rows)]  # the table's order
    panels = [("agreement", ("open_loop",), "agreement with the recorded decisions"),
              ("steps", ("recorded", "closed_loop"), "high-level steps per goal"),
              ("samples", ("recorded", "closed_loop"), "env samples per goal"),
              ("bumps", ("recorded", "closed_loop"), "bumps per goal")]
    panels = [p for p in panels if any(getattr(r, p[0]) is not None for k in keys if k[5] in p[1] for r in groups[k])]
    width = max(4.2, 0.8 * max(sum(k[5] in p[1] for k in keys) for p in panels)) if panels else 4.2
    fig, axes = plt.subplots(1, max(len(panels), 1), figsize=(width * max(len(panels), 1), 4.8), squeeze=False)
    for ax, (metric, modes, label) in zip(axes[0], panels):
        names, means, errs, colours, cstars = [], [], [], [], []
        for key in keys:
            env, world, recorded, opts, planner, mode = key
            rs = [r for r in groups[key] if getattr(r, metric) is not None]
            if mode not in modes or not rs:
                continue
            setting = "".join(f"\n{k.split('.')[-1]}={json.loads(v)}" for k, v in opts)
            names.append(f"{planner}\n{'recorded' if mode == 'recorded' else mode.split('_')[0]}"
                         f"\nof {recorded}\n{world}{setting}")
            if metric == "agreement":
                agreed = np.array([r.agreed for r in rs], dtype=float)
                decided = np.array([r.decisions for r in rs], dtype=float)
                mean = agreed.sum() / decided.sum()
                lo, hi = bootstrap_ratio(agreed, decided) if len(rs) > 1 else (mean - 1, mean - 1)
                err = [[mean - (lo + 1)], [(hi + 1) - mean]]
            else:
                vals = np.array([getattr(r, metric) for r in rs], dtype=float)
                mean = vals.mean()
                half = stats.t.ppf(0.975, len(vals) - 1) * vals.std(ddof=1) / np.sqrt(len(vals)) if len(vals) > 1 else 0.0
                err = [[half], [half]]
            means.append(mean)
            errs.append(err)
            colours.append("tab:gray" if mode == "recorded" else "tab:blue" if mode == "open_loop" else "tab:orange")
            cs = [r.cstar for r in rs if r.cstar is not None]
            cstars.append(float(np.mean(cs)) if cs and metric == "steps" else None)
        x = np.arange(len(names))
        yerr = np.array(errs).reshape(len(errs), 2).T if errs else None
        ax.bar(x, means, yerr=yerr, color=colours, capsize=3)
        for i, c in enumerate(cstars):
            if c is not None:
                ax.hlines(c, i - 0.4, i + 0.4, colors="k", linestyles="dashed")
        ax.set_xticks(x, names, fontsize=7)
        ax.set_title(label, fontsize=9)
        if metric == "agreement":
            ax.set_ylim(0, 1.05)
    fig.suptitle("replay compare: grey recorded, orange closed loop, blue open loop; bars: 95% intervals; dashed: C*",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def rows_json(rows: list[Row]) -> list[dict[str, Any]]:
    return [asdict(r) for r in rows]


__all__ = ["MODES", "Row", "aggregate", "closed_loop", "compare", "divergence_lines", "error_line", "errors",
           "format_paired", "format_table", "open_loop", "paired", "plot", "recorded_rows", "rows_json", "varying_options"]
