"""The exact solver from every start/goal placement of W_h on 10 x 10, against (0, 0) -> (9, 9).

    python benchmarks/exact_placements.py [--out benchmarks/results/exact_placements.json] [--plot FILE.png]

Every placement where W_h is solvable: a start in row 0 and a goal in row 9, or the reverse (rows
1-8 hold a wall in some world). Each is measured twice: through the symbolic bench's own run
(``python -m ink.bench symbolic --planner exact --worlds h --start X Y --goal X' Y'``: its seconds
per world, which include acting out the policy in the 80 worlds) and the solver alone (C* from the
start: seconds and nodes). Prints the slowest placements and the ratio to the corner placement.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
from tqdm import tqdm

from ink.bench.symbolic import _one
from ink.envs.priors import named_belief
from ink.planners.exact import ExactSolver


def measure(start: tuple[int, int], goal: tuple[int, int]) -> dict:
    mean, per_world, _, n, _ = _one(("exact", "h", 0, start, goal, []))
    solver = ExactSolver(named_belief("h", start=start, goal=goal), goal)
    t0 = time.perf_counter()
    value = solver.value(start)
    return {"start": start, "goal": goal, "mean_steps": mean, "c_star": value, "bench_s_per_world": per_world,
            "solve_s": time.perf_counter() - t0, "nodes": solver.nodes, "backend": solver.backend}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out")
    ap.add_argument("--plot")
    args = ap.parse_args()
    placements = [((x, 0), (g, 9)) for x in range(10) for g in range(10)]
    placements += [((x, 9), (g, 0)) for x in range(10) for g in range(10)]
    corner = measure((0, 0), (9, 9))
    rows = [measure(s, g) for s, g in tqdm(placements, desc="placements", unit="placement")]
    for r in rows:
        assert abs(r["mean_steps"] - r["c_star"]) < 1e-9, r  # the policy acted out averages to C*
        r["bench_ratio"] = r["bench_s_per_world"] / corner["bench_s_per_world"]
        r["solve_ratio"] = r["solve_s"] / corner["solve_s"]
    print(f"backend {corner['backend']}; corner (0, 0) -> (9, 9): C* {corner['c_star']:.4f}, bench "
          f"{corner['bench_s_per_world']:.4f} s/world, solve {corner['solve_s']:.4f} s, {corner['nodes']} nodes")
    for key in ("bench_ratio", "solve_ratio"):
        worst = max(rows, key=lambda r: r[key])
        print(f"{key}: max {worst[key]:.2f}x at {worst['start']} -> {worst['goal']} "
              f"(median {np.median([r[key] for r in rows]):.2f}x)")
    worst = max(rows, key=lambda r: r["nodes"])
    print(f"most nodes: {worst['nodes']} at {worst['start']} -> {worst['goal']} ({worst['solve_s']:.4f} s)")
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"corner": corner, "placements": rows}, f, indent=1)
        print(f"wrote {args.out}")
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 2, figsize=(9, 4))
        for ax, (label, rs) in zip(axes, (("start row 0, goal row 9", rows[:100]), ("start row 9, goal row 0", rows[100:]))):
            grid = np.array([r["bench_ratio"] for r in rs]).reshape(10, 10)
            im = ax.imshow(grid, origin="lower", cmap="viridis", vmin=0, vmax=max(5.0, grid.max()))
            ax.set_xlabel("goal x")
            ax.set_ylabel("start x")
            ax.set_title(label, fontsize=9)
            fig.colorbar(im, ax=ax, shrink=0.8, label="bench time / corner's")
        fig.suptitle("exact solver on W_h, every placement (target: below 5x)")
        fig.tight_layout()
        fig.savefig(args.plot, dpi=100)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
