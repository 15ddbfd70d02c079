"""Any-angle subgoals (issue #24): InK-D* with the cell rule and with line-of-sight subgoals, and
SoRB with cleanup after its training, on the point env's three mazes; the paper's protocol
(5 seeds x 10 pairs, first goal from scratch and the first pair again after 75 goals).

    python -m ink.bench continuous --seeds 5 --pairs 10 --goals 75 --set planner.subgoals=cell \\
        --set env.executor.handover=0 --out cell.json
    python -m ink.bench continuous --seeds 5 --pairs 10 --goals 75 --set planner.subgoals=line_of_sight \\
        --set env.executor.handover=0 --out los.json
    (both rules as they were before #36 made polyline subgoals handed over at 0.45 cells the
    point envs' default: each setting given)
    python -m ink.bench continuous --planner sorb --seeds 1 --pairs 10 --goals 75 \\
        --set lowlevel.checkpoint=pointenv_critic --set sorb.prune_failed=true --out sorb.json
    (SoRB: 1 seed, the 10 runs in benchmarks/results/ink_vs_sorb_after75_cleanup_pointenv.json; its
    runs take 25-60 s each, so 5 seeds did not fit the session that measured the others)
    python benchmarks/any_angle.py cell.json los.json sorb.json --out any_angle.json --plot any_angle.png

Prints one table (mean +- sd samples; the ratios the issue's targets name) and draws the paper's
Fig. 3: cumulative samples over the 75 goals, the three curves per maze.
"""

from __future__ import annotations

import argparse
import json

from ink.bench.continuous import plot


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("cell")
    ap.add_argument("los")
    ap.add_argument("sorb")
    ap.add_argument("--out")
    ap.add_argument("--plot")
    args = ap.parse_args()
    rows = []
    for path, label in ((args.cell, "InK-D*, cell subgoals"), (args.los, "InK-D*, line-of-sight subgoals"),
                        (args.sorb, "non-InK SoRB + cleanup")):
        for r in json.load(open(path)):
            rows.append({**r, "label": label})
    by = {(r["label"], r["layout"]): r for r in rows}
    print(f"{'layout':<11} {'rule':<32} {'runs':>4} {'first goal':>16} {'after 75 goals':>16} {'reached all':>11}")
    for layout in dict.fromkeys(r["layout"] for r in rows):
        for label in ("InK-D*, cell subgoals", "InK-D*, line-of-sight subgoals", "non-InK SoRB + cleanup"):
            r = by.get((label, layout))
            if r is None:
                continue
            after = (f"{r['after_goals_samples_mean']:.1f} +- {r['after_goals_samples_std']:.1f}"
                     if r["after_goals_samples_mean"] is not None else "-")
            print(f"{layout:<11} {label:<32} {r['runs']:>4} {r['first_goal_samples_mean']:>8.1f} +- "
                  f"{r['first_goal_samples_std']:<5.1f} {after:>16} {r['after_goals_runs']:>11}")
        cell, los, sorb = (by.get((lab, layout)) for lab in ("InK-D*, cell subgoals", "InK-D*, line-of-sight subgoals",
                                                               "non-InK SoRB + cleanup"))
        if cell and los:
            print(f"{'':<11} line of sight / cell: first goal {los['first_goal_samples_mean'] / cell['first_goal_samples_mean']:.3f}, "
                  f"after 75 goals {los['after_goals_samples_mean'] / cell['after_goals_samples_mean']:.3f}")
        if los and sorb and sorb["after_goals_samples_mean"]:
            print(f"{'':<11} line of sight / SoRB + cleanup, after 75 goals: "
                  f"{los['after_goals_samples_mean'] / sorb['after_goals_samples_mean']:.3f}")
    if args.out:
        with open(args.out, "w") as f:
            json.dump(rows, f, indent=1)
        print(f"wrote {args.out}")
    if args.plot:
        plot(rows, args.plot)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
