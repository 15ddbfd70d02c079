"""The ant in the maze: success, falls and samples per start-goal pair class of AntMaze U, and on
random pairs in a larger layout (``python -m ink.bench antmaze``).

    python -m ink.bench antmaze --seeds 20                          # the shipped ant, every class
    python -m ink.bench antmaze --checkpoint logs/train/ant_maze/snapshots/ppo_05000000.pt --classes end_to_end

Classes of the U (free cells (0,0) (1,0) (2,0) (2,1) (2,2) (1,2) (0,2), one corridor around the
inner wall), each in both directions: ``straight`` (0,0)<->(2,0), ``turn`` (1,0)<->(2,1),
``end_to_end`` (0,0)<->(0,2) (the benchmark pair). ``--large LAYOUT... --pairs N`` adds N random
pairs in each (``--min-distance`` cells apart along the maze, ``--large-seeds`` runs each) and,
for a layout with a standard pair (gymnasium-robotics' ``gr_medium``, ``gr_large``), that pair:

    python -m ink.bench antmaze --classes --large gr_medium gr_large --pairs 20 --min-distance 5 --large-seeds 2
 Every run is a ``python -m ink.run env=antmaze ...`` run (InK-D* by default), so its
row's ``run_details`` hold each command.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

import numpy as np

from ink.bench import at_least_one
from ink.bench.continuous import pairs, run_layout
from ink.config import ConfigError, group_option_names
from ink.loop.outcome import Outcome

CLASSES: dict[str, tuple[tuple[int, int], tuple[int, int]]] = {
    "straight": ((0, 0), (2, 0)), "turn": ((1, 0), (2, 1)), "end_to_end": ((0, 0), (0, 2)),
}


def evaluate(classes: list[str], seeds: int, planner: str, extra: list[str], large: list[str], pairs: int,
             progress: Any = None, seed0: int = 0, large_seeds: int = 1, min_distance: int = 0) -> list[dict[str, Any]]:
    """One row per class and direction, and for each ``large`` layout one of random pairs and one of
    its standard pair (if it has one); run i of a pair has seed ``seed0 + 1000 i``."""
    from ink.envs.layouts import load_layout

    rows = []
    for name in classes:
        s, g = CLASSES[name]
        for label, pair in ((f"{name} ->", (s, g)), (f"{name} <-", (g, s))):
            rows.append(_row(label, run_layout("antmaze", "u", planner, seeds, 1, 0, extra, pair, progress=progress, seed0=seed0)))
    for layout in large:
        rows.append(_row(f"{layout} random", run_layout("antmaze", layout, planner, large_seeds, pairs, 0, extra,
                                                       progress=progress, seed0=seed0, min_distance=min_distance)))
        pair = load_layout(layout).pair
        if pair is not None:
            rows.append(_row(f"{layout} standard", run_layout("antmaze", layout, planner, large_seeds * pairs, 1, 0, extra,
                                                             pair, progress=progress, seed0=seed0)))
    return rows


def _row(label: str, r: dict[str, Any]) -> dict[str, Any]:
    reached = [d["first_goal_samples"] for d in r["run_details"] if d["outcome"] == Outcome.REACHED]
    # a tumble: the ant went past lying on its side (up-z < 0), which ends a run unless it can right itself
    tumbles = sum(d["lowest_up"] is not None and d["lowest_up"] < 0.0 for d in r["run_details"])
    falls, righted = (sum(d.get(k, 0) for d in r["run_details"]) for k in ("falls", "righted"))
    return {"class": label, "runs": r["runs"], "reached": r["reached_first"], "flips": r["outcomes_first"].get(Outcome.FAILED, 0),
            "tumbles": tumbles, "falls": falls, "righted": righted,
            "step_cap": r["outcomes_first"].get(Outcome.STEP_CAP, 0), "success": r["reached_first"] / r["runs"],
            "samples_mean": float(np.mean(reached)) if reached else None,
            "samples_std": float(np.std(reached)) if reached else None,
            "samples_median": float(np.median(reached)) if reached else None,
            "seconds_per_run": r["seconds_per_first_goal"], "layout": r["layout"], "lowlevel": r["lowlevel"],
            "run_details": r["run_details"]}


def format_table(rows: list[dict[str, Any]]) -> str:
    head = (f"{'class':<20} {'runs':>4} {'reached':>7} {'flips':>5} {'tumbles':>7} {'falls':>5} {'righted':>7} "
            f"{'capped':>6} {'success':>7} {'samples (reached)':>20} {'median':>7} {'s/run':>6}")
    lines = [head, "-" * len(head)]
    for r in rows:
        samples = f"{r['samples_mean']:.1f} +- {r['samples_std']:.1f}" if r["samples_mean"] is not None else "-"
        median = f"{r['samples_median']:.0f}" if r.get("samples_median") is not None else "-"
        seconds = f"{r['seconds_per_run']:.1f}" if r.get("seconds_per_run") is not None else "-"
        lines.append(f"{r['class']:<20} {r['runs']:>4} {r['reached']:>7} {r['flips']:>5} {r['tumbles']:>7} "
                     f"{r.get('falls', 0):>5} {r.get('righted', 0):>7} {r['step_cap']:>6} {r['success']:>7.2f} {samples:>20} {median:>7} {seconds:>6}")
    total = sum(r["runs"] for r in rows)
    lines.append(f"{'all':<20} {total:>4} {sum(r['reached'] for r in rows):>7} {sum(r['flips'] for r in rows):>5} "
                 f"{sum(r['tumbles'] for r in rows):>7} {sum(r.get('falls', 0) for r in rows):>5} "
                 f"{sum(r.get('righted', 0) for r in rows):>7} {sum(r['step_cap'] for r in rows):>6} "
                 f"{sum(r['reached'] for r in rows) / total:>7.2f}")
    lines.append("flips: runs a fall ended (the ant down and not righted); tumbles: runs whose ant went past lying "
                 "on its side (up-z < 0), caught or not; falls / righted: the monitor's fell / righted events (the "
                 "righting policy took the body / it stood again); s/run: wall-clock seconds a run (planning and simulation)")
    return "\n".join(lines)


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--classes", nargs="*", default=list(CLASSES), choices=list(CLASSES),
                    help="the U's pair classes (none: --classes alone, e.g. with --large)")
    ap.add_argument("--seeds", type=at_least_one, default=20, help="runs per pair (seeds SEED0 + 1000 i)")
    ap.add_argument("--seed0", type=int, default=0, help="first seed (training selects snapshots on seed0=500000, apart from these)")
    ap.add_argument("--planner", default="dstar")
    ap.add_argument("--checkpoint", help="the ant's checkpoint (a name or a path; default: the shipped one)")
    ap.add_argument("--lowlevel", choices=[o for o in group_option_names("lowlevel") if o != "scripted"],
                    help="default: lowlevel=ant (the ant with its recovery); ant_steady: the stage-5 ant, deterministic")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a Hydra override for every run")
    ap.add_argument("--large", nargs="+", default=[], help="also random pairs in these layouts, e.g. gr_medium gr_large")
    ap.add_argument("--pairs", type=at_least_one, default=20, help="random pairs in each --large layout")
    ap.add_argument("--large-seeds", type=at_least_one, default=1, help="runs per --large pair (seeds SEED0 + 1000 i)")
    ap.add_argument("--min-distance", type=int, default=0, help="--large pairs at least this many cells apart")
    ap.add_argument("--out")


def main(args: argparse.Namespace) -> list[dict[str, Any]]:
    from tqdm import tqdm

    if args.seeds < 1 or args.pairs < 1:
        raise ConfigError("--seeds and --pairs must be >= 1 (use --classes to run fewer pair classes)")
    if not args.classes and not args.large:
        raise ConfigError("nothing to run: --classes with no class runs none of the U's pairs; name classes "
                         f"({', '.join(CLASSES)}) or add --large LAYOUT...")
    extra = list(args.set)
    if args.lowlevel:
        extra.insert(0, f"lowlevel={args.lowlevel}")
    if args.checkpoint:
        extra.append(f"lowlevel.checkpoint={args.checkpoint}")
    from ink.envs.layouts import load_layout

    for layout in args.large:  # a --min-distance the maze cannot give fails here, before any run
        pairs(layout, 1, None, min_distance=args.min_distance)
    standard = sum(load_layout(layout).pair is not None for layout in args.large)
    total = len(args.classes) * 2 * args.seeds + (len(args.large) + standard) * args.pairs * args.large_seeds
    with tqdm(total=total, desc="ant runs", unit="run") as bar:
        rows = evaluate(args.classes, args.seeds, args.planner, extra, args.large, args.pairs, bar, args.seed0,
                        args.large_seeds, args.min_distance)
    print(format_table(rows))
    if args.out:
        with open(args.out, "w") as f:
            json.dump(rows, f, indent=2)
        print(f"wrote {args.out}")
    return rows
