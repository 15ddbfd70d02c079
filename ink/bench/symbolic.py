"""Symbolic planner table: expected steps over W_h / W_v / W_hv, beside the paper's values.

    python -m ink.bench symbolic --planner dstar bwts bamcp --worlds h v hv --seeds 10 --jobs 2
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ink.belief import named_belief
from ink.evaluate import evaluate
from ink.planners import make_planner

#: The paper's Tables 1 and 4 (expected steps), keyed by (planner label, worlds).
PAPER: dict[tuple[str, str], float] = {
    ("dstar", "h"): 24.56, ("dstar", "v"): 23.19, ("dstar", "hv"): 23.88,
    ("bwts", "h"): 21.22, ("bwts", "v"): 21.22, ("bwts", "hv"): 23.36,
    ("bamcp(0.6)", "h"): 28.42, ("bamcp(0.6)", "v"): 28.89, ("bamcp(0.6)", "hv"): 40.42,
    ("bamcp(1.0)", "h"): 49.61, ("bamcp(1.0)", "v"): 54.76, ("bamcp(1.0)", "hv"): 50.81,
    ("bamcp(0.9)", "h"): 45.85, ("bamcp(0.9)", "v"): 50.55, ("bamcp(0.9)", "hv"): 50.70,
}
DETERMINISTIC = {"astar", "dstar", "exact"}


@dataclass
class Row:
    planner: str
    worlds: str
    n_worlds: int
    mean_steps: float
    std_steps: float
    seconds_per_world: float
    paper_mean_steps: float | None
    seeds: int
    failures: int
    per_seed_means: list[float]


def _label(planner: str, options: dict[str, Any]) -> str:
    return f"bamcp({options.get('prior', 0.6)})" if planner == "bamcp" else planner


def _one(args: tuple[str, dict[str, Any], str, int, tuple[int, int], tuple[int, int]]) -> tuple[float, float, int, int]:
    planner_name, options, worlds, seed, start, goal = args
    belief = named_belief(worlds, start=start, goal=goal)
    kwargs = dict(options)
    if planner_name not in ("astar", "dstar"):
        kwargs.update(belief=belief, seed=seed)
    planner = make_planner(planner_name, **kwargs)
    t0 = time.perf_counter()
    ev = evaluate(planner, belief, start, goal)
    seconds = time.perf_counter() - t0
    failures = sum(w.outcome != "reached" for w in ev.worlds)
    return ev.mean_steps, seconds / len(belief), failures, len(belief)


def run(planners: list[str], worlds: list[str], seeds: int, jobs: int, start: tuple[int, int],
        goal: tuple[int, int], options: dict[str, dict[str, Any]] | None = None,
        progress: bool = True) -> list[Row]:
    options = options or {}
    tasks, keys = [], []
    for p in planners:
        n_seeds = 1 if p in DETERMINISTIC else seeds
        for w in worlds:
            for s in range(n_seeds):
                tasks.append((p, options.get(p, {}), w, s, start, goal))
                keys.append((p, w))
    if jobs > 1:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            results = _progress(pool.map(_one, tasks), len(tasks), progress)
    else:
        results = _progress(map(_one, tasks), len(tasks), progress)
    grouped: dict[tuple[str, str], list[tuple[float, float, int, int]]] = {}
    for key, res in zip(keys, results):
        grouped.setdefault(key, []).append(res)
    rows = []
    for (p, w), res in grouped.items():
        means = np.array([r[0] for r in res])
        label = _label(p, options.get(p, {}))
        rows.append(Row(label, w, res[0][3], float(means.mean()), float(means.std()),
                        float(np.mean([r[1] for r in res])), PAPER.get((label, w)),
                        len(res), int(sum(r[2] for r in res)), [float(m) for m in means]))
    return rows


def _progress(it, total: int, on: bool) -> list:
    if not on:
        return list(it)
    from tqdm import tqdm

    return list(tqdm(it, total=total, desc="planner x worlds x seed", unit="run"))


def format_table(rows: list[Row]) -> str:
    head = f"{'planner':<12} {'worlds':<6} {'n':>4} {'mean steps':>16} {'paper':>7} {'s/world':>9} {'fail':>5}"
    lines = [head, "-" * len(head)]
    for r in rows:
        ms = f"{r.mean_steps:.2f}" + (f" +- {r.std_steps:.2f}" if r.seeds > 1 else "")
        paper = f"{r.paper_mean_steps:.2f}" if r.paper_mean_steps is not None else "-"
        lines.append(f"{r.planner:<12} {r.worlds:<6} {r.n_worlds:>4} {ms:>16} {paper:>7} {r.seconds_per_world:>9.4f} {r.failures:>5}")
    return "\n".join(lines)


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--planner", nargs="+", default=["dstar"], help="planners to compare (astar, dstar, bwts, bamcp, exact)")
    ap.add_argument("--worlds", nargs="+", default=["h", "v", "hv"], choices=["h", "v", "hv"])
    ap.add_argument("--seeds", type=int, default=1, help="seeds for stochastic planners (mean +- std over seeds)")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes")
    ap.add_argument("--start", type=int, nargs=2, default=[0, 0], metavar=("X", "Y"))
    ap.add_argument("--goal", type=int, nargs=2, default=[9, 9], metavar=("X", "Y"))
    ap.add_argument("--set", action="append", default=[], metavar="PLANNER.KEY=VALUE",
                    help="planner option, e.g. bwts.iterations=2000 or bamcp.prior=0.9 (repeatable)")
    ap.add_argument("--out", help="write the rows as JSON to this file")


def parse_options(items: list[str]) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for item in items:
        try:
            key, value = item.split("=", 1)
            planner, opt = key.split(".", 1)
        except ValueError:
            raise SystemExit(f"--set {item!r}: expected PLANNER.KEY=VALUE, e.g. bwts.iterations=2000") from None
        try:
            parsed: Any = json.loads(value)
        except json.JSONDecodeError:
            parsed = value
        out.setdefault(planner, {})[opt] = parsed
    return out


def main(args: argparse.Namespace) -> list[Row]:
    rows = run(args.planner, args.worlds, args.seeds, args.jobs, tuple(args.start), tuple(args.goal),
               parse_options(args.set))
    print(format_table(rows))
    if args.out:
        with open(args.out, "w") as f:
            json.dump([asdict(r) for r in rows], f, indent=2)
        print(f"wrote {args.out}")
    return rows
