"""Near the physical floor (issue #36): InK-D* after 75 goals on the point env's mazes, each
subgoal lever alone and together, against the floor (``ink/envs/floor.py``) and SoRB + cleanup.

    python benchmarks/near_floor.py run DIR            # every configuration's 150 runs (resumable: a done one is kept)
    python benchmarks/near_floor.py run DIR --only today handover --env pointmaze --layouts u gr_medium --goals 20
    python benchmarks/near_floor.py table DIR [--sorb SORB.json] [--out rows.json] [--plot floor.png]
    python benchmarks/near_floor.py where DIR/NAME.json [--out where.json]   # where the rest goes, from traces

``run`` makes one ``python -m ink.bench continuous`` per configuration (the paper's protocol: 5
seeds x 10 pairs per maze, the first goal from scratch, then 75 random goals and the first pair
again), its command printed first and its rows written to ``DIR/NAME.json``. ``table`` prints, per
maze, each configuration's mean samples (first goal, after 75 goals), its ratio to the floor, and
the paired ratio to ``today`` (run i of both has the same seed and pair) with its 95% bootstrap
interval; ``--sorb`` adds the paired ratio to SoRB + cleanup after its training (its rows from
``python -m ink.bench continuous --planner sorb ... --set lowlevel.checkpoint=pointenv_critic
--set sorb.prune_failed=true --goals 75``).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from ink.bench.paired import paired_difference

TARGETS = {"four_rooms": 1.15, "medium": 1.15, "hard": 1.25}  # samples after 75 goals over the floor (#36)
HANDOVER = ["--set", "env.executor.handover=0.45"]
STOP = ["--set", "env.executor.handover=0"]  # no hand-over: every subgoal reached at lowlevel.radius
NEAR = ["--set", "planner.clearance=0.05"]  # straight moves pass half as near walls as by default (0.1 cells)
REACH6 = ["--checkpoint", "pointenv_reach6"]  # the SAC low level trained on goals up to 6 cells
#: the levers (docs/results.md, "Near the physical floor"), each setting given (the point envs'
#: default since #36 is polyline+handover); "today" is line of sight, the best rule before #36
CONFIGS: dict[str, list[str]] = {
    "today": ["--set", "planner.subgoals=line_of_sight", *STOP],
    "handover": ["--set", "planner.subgoals=line_of_sight", *HANDOVER],
    "polyline": ["--set", "planner.subgoals=polyline", *STOP],
    "shortest": ["--set", "planner.subgoals=shortest", *STOP],
    "reach6": ["--set", "planner.subgoals=line_of_sight", *STOP, *REACH6],
    "polyline+handover": ["--set", "planner.subgoals=polyline", *HANDOVER],
    "shortest+handover": ["--set", "planner.subgoals=shortest", *HANDOVER],
    "all": ["--set", "planner.subgoals=shortest", *HANDOVER, *REACH6],
    "geodesic": ["--set", "planner.subgoals=geodesic", *STOP],
    "geodesic+handover": ["--set", "planner.subgoals=geodesic", *HANDOVER],
    "polyline+handover+clearance0.05": ["--set", "planner.subgoals=polyline", *HANDOVER, *NEAR],
    "geodesic+handover+clearance0.05": ["--set", "planner.subgoals=geodesic", *HANDOVER, *NEAR],
}


def run(args: argparse.Namespace) -> None:
    args.dir.mkdir(parents=True, exist_ok=True)
    for name in args.only or CONFIGS:
        out = args.dir / f"{name}.json"
        if out.is_file():
            print(f"{name}: {out} exists, kept")
            continue
        extra = [a for a in CONFIGS[name] if not (args.env != "pointenv" and a in REACH6)]
        if args.env != "pointenv" and any(a in REACH6 for a in CONFIGS[name]):
            print(f"{name}: the reach-6 checkpoint is the point env's; {args.env} keeps its own low level")
        cmd = [sys.executable, "-m", "ink.bench", "continuous", "--env", args.env, "--layouts", *args.layouts,
               "--seeds", str(args.seeds), "--pairs", str(args.pairs), "--goals", str(args.goals), *extra,
               "--out", str(out.with_suffix(".part"))]
        print(" ".join(cmd[1:]), flush=True)
        subprocess.run(cmd, check=True)
        out.with_suffix(".part").rename(out)  # only a finished bench counts as done


def write(path: str | None, rows: list[dict]) -> None:
    if path:
        Path(path).write_text(json.dumps(rows, indent=1))
        print(f"wrote {path}")


def paired(cand: dict, base: dict, key: str = "after_goals_samples") -> dict | None:
    both = [(c[key], b[key]) for c, b in zip(cand["run_details"], base["run_details"])
            if c[key] is not None and b[key] is not None]
    if len(both) < 2:
        return None
    return paired_difference(*map(np.array, zip(*both)))


def table(args: argparse.Namespace) -> None:
    rows = {p.stem: json.load(open(p)) for p in sorted(args.dir.glob("*.json")) if p.stem in CONFIGS}
    if "today" not in rows:
        raise SystemExit(f"{args.dir}/today.json is missing: run `python benchmarks/near_floor.py run {args.dir}` first")
    sorb = {r["layout"]: r for r in json.load(open(args.sorb))} if args.sorb else {}
    out = []
    print(f"{'layout':<11} {'configuration':<18} {'runs':>4} {'first goal':>10} {'after N':>8} {'floor':>6} "
          f"{'x floor':>7} {'after N vs today (paired, 95%)':>32} {'first goal vs today':>26} "
          f"{'after N vs SoRB + cleanup':>32}")
    for layout in dict.fromkeys(r["layout"] for r in rows["today"]):
        base = next(r for r in rows["today"] if r["layout"] == layout)
        for name in (n for n in CONFIGS if n in rows):
            r = next(x for x in rows[name] if x["layout"] == layout)
            after = r["after_goals_samples_mean"]
            vs = paired(r, base) if name != "today" else None
            vs_sorb = paired(r, sorb[layout]) if layout in sorb else None
            first_vs = paired(r, base, "first_goal_samples") if name != "today" else None

            def fmt(p: dict | None) -> str:
                return "-" if p is None else (f"{1 + p['relative']:.3f} [{1 + p['relative_ci'][0]:.3f}, "
                                              f"{1 + p['relative_ci'][1]:.3f}] ({p['pairs']})")

            ratio = r.get("after_goals_floor_ratio")
            through = "" if r["after_goals_runs"] == r["runs"] else f" ({r['after_goals_runs']} through)"
            print(f"{layout:<11} {name:<18} {r['runs']:>4} {r['first_goal_samples_mean']:>10.1f} "
                  f"{'-' if after is None else f'{after:.1f}{through}':>8} "
                  f"{r['floor_mean'] if r['floor_mean'] is None else round(r['floor_mean'], 1)!s:>6} "
                  f"{'-' if ratio is None else f'{ratio:.3f}':>7} {fmt(vs):>32} {fmt(first_vs):>26} {fmt(vs_sorb):>32}")
            out.append({"layout": layout, "configuration": name, "overrides": CONFIGS[name], "runs": r["runs"],
                        "first_goal_samples_mean": r["first_goal_samples_mean"], "after_goals_samples_mean": after,
                        "after_goals_runs": r["after_goals_runs"], "floor_mean": r["floor_mean"],
                        "after_goals_floor_ratio": ratio, "vs_today": vs, "first_goal_vs_today": first_vs,
                        "vs_sorb_cleanup": vs_sorb})
        if layout in sorb:
            s = sorb[layout]
            print(f"{layout:<11} {'SoRB + cleanup':<18} {s['runs']:>4} {s['first_goal_samples_mean']:>10.1f} "
                  f"{s['after_goals_samples_mean'] if s['after_goals_samples_mean'] is None else round(s['after_goals_samples_mean'], 1)!s:>8}"
                  f" ({s['after_goals_runs']} of {s['runs']} runs through the 75 goals)")
    write(args.out, out)
    if args.markdown:
        print(markdown(out, sorb))
    if args.plot:
        plot(out, args.plot)
        print(f"wrote {args.plot}")


def where(args: argparse.Namespace) -> None:
    """Where the samples above the floor go, from the traces of one configuration's runs (each run
    made again with its trace, its command from the rows): per after-N-goals repeat, the subgoals'
    route (start, each subgoal's point, in the Chebyshev metric: what a perfect controller would
    take along them) against the geodesic, and the samples against that route."""
    import shlex
    import tempfile

    from ink.bench.continuous import one_run
    from ink.compose import compose
    from ink.trace import read_trace
    from ink.trace.messages import Subgoal

    rows = json.load(open(args.rows))
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for r in rows:
            route_excess, exec_excess, subgoals, floor, samples = [], [], [], [], []
            for d in r["run_details"][: args.runs]:
                if d["after_goals_samples"] is None or d["floor"] is None:
                    continue
                overrides = shlex.split(d["command"])[3:]  # python -m ink.run OVERRIDES
                trace = Path(tmp) / "t.mcap"
                res = one_run(overrides, trace)
                last = len(res.goals) - 1
                subs = [m for m in read_trace(trace).on(Subgoal.channel) if m.goal_index == last]
                cfg = compose(overrides)
                scale = float(cfg.env.resize) / int(cfg.env.resolution)  # world units a knowledge cell
                radius = float(cfg.lowlevel.radius) * scale
                here = (np.array(subs[0].from_cell) + 0.5) * scale
                route = 0.0
                for m in subs:
                    aim = (np.array(m.target) if m.target is not None else np.array(m.cell) + 0.5) * scale
                    route += float(np.abs(aim - here).max())
                    here = aim
                route -= radius  # the goal's (the floor is less it too)
                floor.append(d["floor"])
                samples.append(res.goals[-1].samples)
                route_excess.append(route - d["floor"])
                exec_excess.append(res.goals[-1].samples - route)
                subgoals.append(len(subs))
            line = {"layout": r["layout"], "runs": len(floor), "floor": float(np.mean(floor)),
                    "samples": float(np.mean(samples)), "subgoals": float(np.mean(subgoals)),
                    "route_over_floor": float(np.mean(route_excess)), "samples_over_route": float(np.mean(exec_excess))}
            out.append(line)
            print(f"{r['layout']:<11} {line['runs']} runs: floor {line['floor']:.1f}, samples {line['samples']:.1f} = floor "
                  f"+ {line['route_over_floor']:.1f} (the subgoals' route is longer than the geodesic) + "
                  f"{line['samples_over_route']:.1f} (execution over that route); {line['subgoals']:.1f} subgoals")
    write(args.out, out)


def markdown(out: list[dict], sorb: dict) -> str:
    """The table as docs/results.md shows it."""
    def fmt(p: dict | None) -> str:
        return "-" if p is None else f"{1 + p['relative']:.3f} [{1 + p['relative_ci'][0]:.3f}, {1 + p['relative_ci'][1]:.3f}]"

    lines = ["| maze | configuration | first goal | vs today | after N goals | vs today | x floor | vs SoRB + cleanup |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for o in out:
        after = "-" if o["after_goals_samples_mean"] is None else f"{o['after_goals_samples_mean']:.1f}"
        if o["after_goals_runs"] != o["runs"]:
            after += f" ({o['after_goals_runs']} of {o['runs']} through)"
        ratio = "-" if o["after_goals_floor_ratio"] is None else f"{o['after_goals_floor_ratio']:.3f}"
        lines.append(f"| {o['layout']} | {o['configuration']} | {o['first_goal_samples_mean']:.1f} | "
                     f"{fmt(o['first_goal_vs_today'])} | {after} | {fmt(o['vs_today'])} | {ratio} | "
                     f"{fmt(o['vs_sorb_cleanup'])} |")
    for layout, s in sorb.items():
        after = "-" if s["after_goals_samples_mean"] is None else f"{s['after_goals_samples_mean']:.1f}"
        lines.append(f"| {layout} | SoRB + cleanup, after its training | {s['first_goal_samples_mean']:.1f} | - | {after} "
                     f"({s['after_goals_runs']} of {s['runs']} through) | - | - | - |")
    return "\n".join(lines)


def plot(out: list[dict], path: str) -> None:
    """After-75-goals samples over the floor, per maze and configuration (bars; 1 = the floor,
    dashed: the issue's target)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    layouts = list(dict.fromkeys(o["layout"] for o in out))
    names = list(dict.fromkeys(o["configuration"] for o in out))
    fig, ax = plt.subplots(figsize=(10, 4.2))
    width = 0.8 / len(names)
    for i, name in enumerate(names):
        vals = [next((o["after_goals_floor_ratio"] or 0 for o in out if o["layout"] == lay and o["configuration"] == name), 0)
                for lay in layouts]
        ax.bar(np.arange(len(layouts)) + i * width, vals, width, label=name, color=plt.cm.tab20(i % 20))  # one colour each
    ax.axhline(1.0, color="k", lw=0.8)
    for j, lay in enumerate(layouts):  # the targets: 1.15x on Four Rooms and Medium, 1.25x on Hard
        target = TARGETS.get(lay)
        if target:
            ax.hlines(target, j - 0.1, j + 0.9, colors="k", linestyles="dashed", lw=0.8)
    ax.set_xticks(np.arange(len(layouts)) + width * (len(names) - 1) / 2, layouts)
    ax.set_ylim(0.9, None)
    ax.set_ylabel("samples after 75 goals / floor")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="what", required=True)
    r = sub.add_parser("run", help="run every configuration's bench into DIR (a finished one is kept)")
    r.add_argument("dir", type=Path)
    r.add_argument("--only", nargs="+", choices=list(CONFIGS))
    r.add_argument("--env", default="pointenv", choices=["pointenv", "pointmaze"])
    r.add_argument("--layouts", nargs="+", default=["four_rooms", "medium", "hard"])
    r.add_argument("--seeds", type=int, default=5)
    r.add_argument("--pairs", type=int, default=10)
    r.add_argument("--goals", type=int, default=75)
    t = sub.add_parser("table", help="the table of DIR's configurations")
    t.add_argument("dir", type=Path)
    t.add_argument("--sorb", help="SoRB + cleanup rows (the same seeds and pairs)")
    t.add_argument("--out")
    t.add_argument("--plot")
    t.add_argument("--markdown", action="store_true", help="also print the table as docs/results.md shows it")
    w = sub.add_parser("where", help="where the samples above the floor go, from traces of one configuration's runs")
    w.add_argument("rows", help="a configuration's rows (DIR/NAME.json)")
    w.add_argument("--runs", type=int, default=50, help="runs per maze to trace again")
    w.add_argument("--out")
    args = ap.parse_args()
    {"run": run, "table": table, "where": where}[args.what](args)


if __name__ == "__main__":
    main()
