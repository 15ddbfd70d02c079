"""C* on n x n W_hv (one horizontal or vertical wall, one opening) versus D* and BWTS.

    python benchmarks/exact_hv.py 4 5 6 7 8 9 10 11 12    # the compiled search (the default)
    python benchmarks/exact_hv.py --backend python 4 5 6 7  # the Python reference search

Shows how far below D* the optimum lies as the grid grows. ``nodes`` are belief states expanded
(the compiled search counts only those it searches; Python also counts leaves).
"""

from __future__ import annotations

import sys
import time

from ink.core.belief import one_wall_worlds
from ink.loop.evaluate import evaluate
from ink.planners import make_planner
from ink.planners.exact import BudgetExceeded, ExactSolver


def main(sizes: list[int], backend: str = "auto") -> None:
    print(f"{'n':>3} {'worlds':>6} {'bound':>8} {'C*':>9} {'D*':>8} {'BWTS':>9} {'nodes':>9} {'C* s':>8}")
    for n in sizes:
        goal = (n - 1, n - 1)
        b = one_wall_worlds("h", (n, n), (0, 0), goal).union(one_wall_worlds("v", (n, n), (0, 0), goal))
        solver = ExactSolver(b, goal, node_budget=50_000_000, backend=backend)
        import numpy as np

        bound = solver.bound(0, np.arange(len(b)))
        t0 = time.perf_counter()
        try:
            cstar = f"{solver.value((0, 0)):.5f}"
        except BudgetExceeded:
            cstar = "budget"
        secs = time.perf_counter() - t0
        dstar = evaluate(make_planner("dstar"), b, (0, 0), goal).mean_steps
        bwts = evaluate(make_planner("bwts", belief=b, iterations=2000, rebuild_iterations=500), b, (0, 0), goal).mean_steps
        print(f"{n:>3} {len(b):>6} {bound:>8.4f} {cstar:>9} {dstar:>8.4f} {bwts:>9.5f} {solver.nodes:>9} {secs:>8.2f}", flush=True)


if __name__ == "__main__":
    args = sys.argv[1:]
    backend = "auto"
    if args[:1] == ["--backend"]:
        backend, args = args[1], args[2:]
    main([int(a) for a in args] or [4, 5, 6, 7], backend)
