"""The comparison report of ``python -m replay compare`` over its rows (:class:`replay.compare.Row`):
one line per group (env, layout, recorded planner, the sweep's other varying options, candidate
with its options, mode) with agreement counted over decisions, each candidate's paired difference
against the recorded planner with 95% bootstrap intervals, every first divergence, and the plot.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from ink.bench.paired import bootstrap_ratio, paired_difference
from ink.loop.outcome import Outcome
from replay.compare import METRICS, Row, errors

#: options that vary between replicates of one experiment, not between its settings: the seed and the
#: start-goal pair (a bench's random pairs pool, as its seeds do)
REPLICATE_OPTIONS = ("seed", "env.start", "env.goal")


def setting(r: Row) -> tuple[tuple[str, str], ...]:
    """The row's varying options other than the replicates' (:data:`REPLICATE_OPTIONS`): part of its group."""
    return tuple((k, json.dumps(v)) for k, v in sorted(r.options.items())
                 if k not in REPLICATE_OPTIONS and k != "planner.name")


def candidate(r: Row) -> str:
    """The candidate as the report names it: the planner, and the options it ran with, if any."""
    if not r.candidate_options:
        return r.planner
    return f"{r.planner}[{','.join(o.split('=', 1)[0].split('.')[-1] + '=' + o.split('=', 1)[1] for o in r.candidate_options)}]"


def group_of(r: Row) -> tuple:
    """A report line's key: env, layout, recorded planner, the setting, candidate (with its
    options), mode."""
    return (r.env, r.world, r.recorded_planner, setting(r), candidate(r), r.mode)


def grouped(rows: list[Row]) -> list[tuple[tuple, list[Row]]]:
    """The rows (error rows aside) by group (:func:`group_of`), in the report's order: per env,
    layout, recorded planner and setting, the recorded planner's own lines first, then each mode
    in turn."""
    groups: dict[tuple, list[Row]] = {}
    for r in rows:
        if r.error is None:
            groups.setdefault(group_of(r), []).append(r)
    order = {"recorded": 0, "open_loop": 1, "closed_loop": 2}
    return sorted(groups.items(), key=lambda kv: (kv[0][:4], kv[0][4] != kv[0][2], kv[0][4], order.get(kv[0][5], 3)))


def aggregate(rows: list[Row]) -> list[dict[str, Any]]:
    """One line per group (:func:`grouped`): agreement over all its decisions, other figures
    means over its goals."""
    out = []
    for (env, world, recorded, opts, planner, mode), rs in grouped(rows):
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


#: where a closed loop ran, as a paired line says it
SIMS = {"grid": "closed loop in the grid world", "abstraction": "closed loop in the maze's symbolic abstraction",
        "env": "closed loop in the env with the run's low level"}


def is_baseline(r: Row) -> bool:
    """The recorded planner re-run in closed loop as recorded (no ``--set``): what candidates pair with."""
    return r.mode == "closed_loop" and r.planner == r.recorded_planner and not r.candidate_options


def paired(rows: list[Row]) -> list[dict[str, Any]]:
    """Each closed-loop candidate other than the recorded planner as recorded (another planner, or it
    with other options) against the recorded planner re-run in the same mode (like with like: a
    continuous trace's symbolic closed loop is never paired with the real env's recorded run),
    goal by goal (the same trace and goal), per group and metric: the mean difference (candidate -
    recorded planner) with its 95% bootstrap interval, and the relative change of the total with
    its interval."""
    base = {(r.trace, r.goal_index, r.sim): r for r in rows if is_baseline(r) and r.error is None}
    groups: dict[tuple, list[tuple[Row, Row]]] = {}
    for r in rows:
        if r.mode == "closed_loop" and r.error is None and not is_baseline(r) and (r.trace, r.goal_index, r.sim) in base:
            groups.setdefault((*group_of(r), r.sim), []).append((base[(r.trace, r.goal_index, r.sim)], r))
    out = []
    for (env, world, rec_planner, opts, planner, _mode, sim), pairs in groups.items():
        for metric in METRICS:
            both = [(getattr(a, metric), getattr(b, metric)) for a, b in pairs
                    if getattr(a, metric) is not None and getattr(b, metric) is not None]
            if len(both) < 2:
                continue
            rec_v, cand_v = (np.array(v, dtype=float) for v in zip(*both))
            p = paired_difference(cand_v, rec_v)
            out.append({"env": env, "world": world, "recorded_planner": rec_planner,
                        "setting": {k: json.loads(v) for k, v in opts}, "planner": planner, "metric": metric,
                        "sim": sim, "pairs": p["pairs"], "recorded": p["base_mean"], "candidate": p["candidate_mean"],
                        "difference": p["difference"], "difference_ci": p["difference_ci"],
                        "relative": p["relative"], "relative_ci": p["relative_ci"]})
    return out


def open_loop_gaps(rows: list[Row]) -> list[str]:
    """One line per trace whose finished goals are not all in the open-loop rows (a goal with no
    decision to re-decide: the agent began at its goal), so no goal drops out without a word."""
    goals: dict[str, set] = {}
    decided: dict[str, set] = {}
    for r in rows:
        if r.mode == "recorded":
            goals.setdefault(r.trace, set()).add(r.goal_index)
        elif r.mode == "open_loop" and r.error is None:
            decided.setdefault(r.trace, set()).add(r.goal_index)
    out = []
    for trace, gs in goals.items():
        if trace in decided and gs - decided[trace]:
            missing = sorted(gs - decided[trace])
            out.append(f"open loop: {trace}: {len(missing)} of {len(gs)} goals had no decision to re-decide (the "
                       f"agent began at the goal) and are not in the open-loop rows: goal "
                       f"{', '.join(map(str, missing[:10]))}{' ...' if len(missing) > 10 else ''}")
    return out


def _setting_text(setting: dict[str, Any]) -> str:
    return " ".join(f"{k}={v}" for k, v in setting.items())


def format_table(rows: list[Row]) -> str:
    def f(v: Any, fmt: str) -> str:
        return "-" if v is None else format(v, fmt)

    agg = aggregate(rows)
    show_setting = any(a["setting"] for a in agg)
    sw = max([7] + [len(_setting_text(a["setting"])) for a in agg])
    pw = max([9] + [len(a["planner"]) for a in agg])
    head = (f"{'env':<9} {'world':<11} {'recorded':<9} " + (f"{'setting':<{sw}} " if show_setting else "")
            + f"{'planner':<{pw}} {'mode':<11} {'goals':>5} {'reached':>7} {'decisions':>9} {'agree':>6} {'s/decision':>10} "
            f"{'steps':>8} {'samples':>8} {'bumps':>6} {'C*':>7}")
    lines = [head, "-" * len(head)]
    for a in agg:
        setting = f"{_setting_text(a['setting']):<{sw}} " if show_setting else ""
        lines.append(f"{a['env'][:9]:<9} {a['world'][:11]:<11} {a['recorded_planner'][:9]:<9} {setting}{a['planner']:<{pw}} "
                     f"{a['mode']:<11} {a['goals']:>5} {f(a['reached'], 'd'):>7} {f(a['decisions'], 'd'):>9} "
                     f"{f(a['agreement'], '.3f'):>6} {f(a['seconds_per_decision'], '.5f'):>10} {f(a['steps'], '.2f'):>8} "
                     f"{f(a['samples'], '.1f'):>8} {f(a['bumps'], '.2f'):>6} {f(a['cstar'], '.3f'):>7}")
    for r in errors(rows):
        lines.append(f"{r.env[:9]:<9} {r.world[:11]:<11} {r.recorded_planner[:9]:<9} {candidate(r):<{pw}} {r.mode:<11} "
                     f"FAILED on {r.trace}: {r.error}")
    return "\n".join(lines)


def format_paired(rows: list[Row]) -> list[str]:
    """One line per candidate, group and metric: 'bwts vs dstar re-run (closed loop in ...): samples -12.0% [...]'."""
    lines = []
    for p in paired(rows):
        where = f"{p['env']} {p['world']}" + (f" {_setting_text(p['setting'])}" if p["setting"] else "")
        rel = ""
        if p["relative"] is not None:
            lo, hi = p["relative_ci"]
            rel = f"{100 * p['relative']:+.1f}% [{100 * lo:+.1f}%, {100 * hi:+.1f}%] of the total, "
        lo, hi = p["difference_ci"]
        lines.append(f"{p['planner']} vs {p['recorded_planner']} re-run ({SIMS.get(p['sim'], p['sim'])}; {where}, "
                     f"{p['pairs']} goals paired): "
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


def canonical(rows: list[Row]) -> list[Row]:
    """The rows in one order whatever order they came in (a directory's traces as text sort 0, 1,
    10, ...; shards compared apart and merged come shard by shard): by trace, goal, candidate and
    mode. Every statistic (the seeded bootstraps too) and every listing is over this order, so one
    compare of a corpus and the report of its shards print the same."""
    import re

    def key(r: Row) -> tuple:
        natural = tuple((0, int(t), "") if t.isdigit() else (1, 0, t) for t in re.split(r"(\d+)", r.trace))
        return (natural, -1 if r.goal_index is None else r.goal_index, r.planner, r.mode, json.dumps(r.candidate_options))

    return sorted(rows, key=key)


def print_report(rows: list[Row], out: str | None = None, plot_path: str | None = None) -> bool:
    """The report on stdout, as ``replay compare`` and ``replay report`` print it: the table, a line on
    the failed candidate runs (stderr), the open-loop gaps, the paired lines, the first divergences
    (in ``out`` past 20); then ``out`` (the rows as JSON) and the plot. Returns whether a candidate failed."""
    import sys

    rows = canonical(rows)
    print(format_table(rows))
    failed = errors(rows)
    if failed:
        runs = len({(r.trace, r.planner, r.mode, tuple(r.candidate_options)) for r in rows if r.mode != "recorded"})
        print(f"error: {len(failed)} of {runs} candidate runs failed "
              f"({', '.join(sorted({r.planner for r in failed}))}: the FAILED rows); the other rows stand", file=sys.stderr)
    for line in open_loop_gaps(rows):
        print(line)
    for line in format_paired(rows):
        print(line)
    divergences = divergence_lines(rows)
    if len(divergences) <= 20:
        print("\n".join(divergences)) if divergences else None
    else:
        print(f"  {len(divergences)} first divergences (one per trace, goal and candidate): in --out" if out else
              f"  {len(divergences)} first divergences (one per trace, goal and candidate): --out FILE.json lists them")
    if out:
        write_rows(rows, out)
        print(f"wrote {out}")
    if plot_path:
        plot(rows, plot_path)
        print(f"wrote {plot_path}")
    return bool(failed)


def write_rows(rows: list[Row], path: str) -> None:
    """``--out``: the rows as a JSON list, written a row at a time (a corpus's rows, converted all at
    once, would double the memory they take)."""
    from dataclasses import asdict

    from ink.output import atomic

    with atomic(path) as tmp, open(tmp, "w") as f:
        f.write("[")
        for i, r in enumerate(rows):
            f.write(",\n " if i else "\n ")
            json.dump(asdict(r), f)
        f.write("\n]\n")


def read_rows(files: list[str]) -> tuple[list[Row], list[str]]:
    """The rows of several ``--out`` files (shards of one corpus, compared apart), regrouped as one
    compare over all their traces would group them: the varying options are found again over every
    trace's recorded config (its metadata, a few kB; an option constant within one shard may vary
    across them). Where a trace is no longer on disk, every row keeps the options its own compare
    found, and a warning says so. Returns the rows and the warnings."""
    from pathlib import Path

    from ink.config import ConfigError
    from ink.trace import TraceError, read_metadata
    from replay.compare import flat_config, varying_options
    from replay.rebuild import recorded_config

    rows: list[Row] = []
    fields = set(Row.__dataclass_fields__)
    for name in files:
        try:
            data = json.loads(Path(name).read_text())
        except (OSError, ValueError) as exc:
            raise ConfigError(f"{name}: cannot read rows ({type(exc).__name__}: {exc}); give --out files of "
                              "`python -m replay compare`") from None
        if not isinstance(data, list) or not all(isinstance(d, dict) and {"trace", "planner", "mode"} <= d.keys() for d in data):
            raise ConfigError(f"{name}: not the rows of `python -m replay compare --out` (a JSON list of rows)")
        rows += [Row(**{k: v for k, v in d.items() if k in fields}) for d in data]
    traces = list(dict.fromkeys(r.trace for r in rows))
    configs, gone = {}, []
    for t in traces:
        try:
            configs[t] = flat_config(recorded_config(t, read_metadata(t))[0])
        except (TraceError, OSError):
            gone.append(t)
    if gone:  # regrouping over some traces only would mix two groupings: keep the files' own
        return rows, [f"warning: {len(gone)} of {len(traces)} traces are not readable here ({gone[0]}"
                      f"{', ...' if len(gone) > 1 else ''}): the rows keep the options each compare found, so an "
                      "option that is constant within a file but varies across them does not split the groups"]
    options = dict(zip(configs, varying_options(list(configs.values()))))
    for r in rows:
        r.options = options[r.trace]
    return rows, []


def plot(rows: list[Row], path: str) -> None:
    """One panel per metric (agreement, steps, samples, bumps): a bar per group with its 95%
    interval (steps, samples, bumps: t over goals; agreement: over decisions, bootstrapped over
    goals), recorded bars grey; dashed: C*. (About 65 lines: one figure, drawn top to bottom.)"""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy import stats

    groups = grouped(rows)  # the table's order
    panels = [("agreement", ("open_loop",), "agreement with the recorded decisions"),
              ("steps", ("recorded", "closed_loop"), "high-level steps per goal"),
              ("samples", ("recorded", "closed_loop"), "env samples per goal"),
              ("bumps", ("recorded", "closed_loop"), "bumps per goal")]
    panels = [p for p in panels if any(getattr(r, p[0]) is not None for k, rs in groups if k[5] in p[1] for r in rs)]
    width = max(4.2, 0.8 * max(sum(k[5] in p[1] for k, _ in groups) for p in panels)) if panels else 4.2
    fig, axes = plt.subplots(1, max(len(panels), 1), figsize=(width * max(len(panels), 1), 4.8), squeeze=False)
    for ax, (metric, modes, label) in zip(axes[0], panels):
        names, means, errs, colours, cstars = [], [], [], [], []
        for (env, world, recorded, opts, planner, mode), group in groups:
            rs = [r for r in group if getattr(r, metric) is not None]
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
    from ink.output import save_figure

    save_figure(fig, path)


__all__ = ["aggregate", "grouped", "candidate", "divergence_lines", "format_paired", "is_baseline", "open_loop_gaps",
           "format_table", "group_of", "paired", "plot", "print_report", "read_rows", "write_rows"]
