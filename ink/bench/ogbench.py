"""InK on OGBench's own tasks (``python -m ink.bench ogbench``; the ``ogbench`` extra).

    python -m ink.bench ogbench --mazes medium large giant --body point --seeds 10
    python -m ink.bench ogbench --mazes giant --body ant --seeds 10
    python -m ink.bench ogbench --body ant --protocol incremental                 the map carried over
    python -m ink.bench ogbench --body ant --planner bwts --set planner.belief=og_mazes   a structural prior

OGBench's protocol (Park et al., ICLR 2025, the ``navigate`` tasks): each of a maze's five
evaluation tasks, run from a fresh episode (``env.task=T``: OGBench's start and goal, its reset
noise), **the knowledge map unknown at its start**; a success is OGBench's own (its step's
``success``: within ``goal_tol`` of the noisy goal point) within the task's 1000 env steps.
Every episode is ``python -m ink.run env=ogbench env.layout=og_MAZE env.body=BODY env.task=T
seed=S ...`` (the row's ``runs`` hold each command); a run that takes longer than 1000 samples
counts as a failure at 1000, whatever it did after.

``--protocol incremental`` (InK's, the paper's setting): per seed, one run of the five tasks in
order, ``env.tasks=[1,2,3,4,5]``: each goal begins with OGBench's reset at its task's start, and the
map learned so far is kept; each goal is judged as above. A goal not reached at all ends the run
(as every InK run): the tasks after it count as failures, "not run".
``--planner bwts --set planner.belief=og_mazes`` plans over a structural prior instead of an unknown
map: OGBench's medium, large and giant mazes fitted to the grid, each in its four mirror images.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

import numpy as np

from ink.bench import at_least_one
from ink.bench.paired import wilson
from ink.compose import command
from ink.loop.outcome import Outcome

TASKS = (1, 2, 3, 4, 5)
LIMIT = 1000  # OGBench's max_episode_steps of its navigate tasks
#: InK's settings per body: the point is driven straight to its targets (it moves by position),
#: along the plan's polyline; the ant by a trained policy (lowlevel=policy with its checkpoint),
#: handed its next cell 0.45 cells before it reaches a cell's centre (without stopping there: 6-8%
#: fewer samples on each maze, 127 of 149 paired episodes fewer, docs/results.md "OGBench")
BODY = {"point": ["lowlevel=scripted", "env.subgoals=polyline", "env.executor.handover=0.45"],
        "ant": ["lowlevel=policy", "env.executor.handover=0.45"]}


def overrides(maze: str, body: str, task: int | None, seed: int, planner: str, extra: list[str]) -> list[str]:
    """One run's overrides: task ``task``, or (None) the five in sequence (``env.tasks``)."""
    which = f"env.task={task}" if task is not None else f"env.tasks=[{','.join(map(str, TASKS))}]"
    return ["env=ogbench", f"env.layout=og_{maze}", f"env.body={body}", which, f"seed={seed}",
            f"planner={planner}", *BODY[body], *extra]


def _episode(cmd: str, r: Any) -> dict[str, Any]:
    return {"command": cmd, "outcome": r.outcome, "samples": r.samples,
            "success": r.outcome == Outcome.REACHED and r.samples <= LIMIT}


def unknown_map(maze: str, body: str, seeds: range, planner: str, extra: list[str], progress: Any) -> dict[int, list[dict]]:
    """OGBench's protocol: task -> its episodes, each a fresh run with the map unknown."""
    from ink.bench.continuous import one_run

    out: dict[int, list[dict]] = {t: [] for t in TASKS}
    for task in TASKS:
        for seed in seeds:
            o = overrides(maze, body, task, seed, planner, extra)
            out[task].append(_episode(command(o), one_run(o).goals[0]))
            progress.update(1)
    return out


def incremental(maze: str, body: str, seeds: range, planner: str, extra: list[str], progress: Any) -> dict[int, list[dict]]:
    """InK's protocol: task -> its episodes, the goals of one run per seed over the five tasks in order."""
    from ink.bench.continuous import one_run

    out: dict[int, list[dict]] = {t: [] for t in TASKS}
    for seed in seeds:
        o = overrides(maze, body, None, seed, planner, extra)
        goals = one_run(o).goals
        for i, task in enumerate(TASKS):
            out[task].append(_episode(command(o), goals[i]) if i < len(goals) else
                             {"command": command(o), "outcome": "not run", "samples": None, "success": False})
        progress.update(len(TASKS))
    return out


#: protocol -> (its episodes, task -> runs; what the table's title says of it)
PROTOCOLS = {"unknown": (unknown_map, "map unknown at each episode's start"),
             "incremental": (incremental, "the five tasks in order in one run a seed, the map carried over")}


def evaluate(mazes: list[str], body: str, seeds: int, planner: str, extra: list[str], progress: Any,
             protocol: str = "unknown", seed0: int = 0) -> list[dict]:
    """A row per maze and task, and one per maze over its five tasks (``progress``: a bar, told of each
    episode), over seeds ``seed0 .. seed0 + seeds - 1``."""
    episodes = PROTOCOLS[protocol][0]
    rows = []
    for maze in mazes:
        per_task = episodes(maze, body, range(seed0, seed0 + seeds), planner, extra, progress)
        rows += [_row(maze, f"task{t}", runs) for t, runs in per_task.items()]
        rows.append(_row(maze, "all", [r for runs in per_task.values() for r in runs]))
    return rows


def _row(maze: str, task: str, runs: list[dict]) -> dict[str, Any]:
    ok = [r["samples"] for r in runs if r["success"]]
    lo, hi = wilson(len(ok), len(runs))
    return {"maze": maze, "task": task, "runs": len(runs), "successes": len(ok), "success": len(ok) / len(runs),
            "interval95": [round(lo, 3), round(hi, 3)], "samples_per_success": float(np.mean(ok)) if ok else None,
            "reached_late": sum(r["outcome"] == Outcome.REACHED and not r["success"] for r in runs),
            "runs_detail": runs if task != "all" else None}


def format_table(rows: list[dict[str, Any]], body: str, protocol: str = "unknown") -> str:
    head = f"{'maze':<9} {'task':<6} {'runs':>4} {'success':>8} {'95% interval':>15} {'samples/success':>15} {'late':>5}"
    lines = [f"OGBench {body}maze-*-navigate, {PROTOCOLS[protocol][1]}, success within {LIMIT} steps", head,
             "-" * len(head)]
    for r in rows:
        samples = f"{r['samples_per_success']:.0f}" if r["samples_per_success"] is not None else "-"
        lines.append(f"{r['maze']:<9} {r['task']:<6} {r['runs']:>4} {r['success']:>7.0%} "
                     f"{'[' + format(r['interval95'][0], '.0%') + ', ' + format(r['interval95'][1], '.0%') + ']':>15} "
                     f"{samples:>15} {r['reached_late']:>5}")
    lines.append("late: reached, but after OGBench's 1000 steps (a failure in its protocol)")
    return "\n".join(lines)


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--mazes", nargs="+", default=["medium", "large", "giant"], choices=["medium", "large", "giant", "teleport"])
    ap.add_argument("--body", default="point", choices=sorted(BODY))
    ap.add_argument("--seeds", type=at_least_one, default=10, help="episodes per task (seeds SEED0 .. SEED0 + N - 1)")
    ap.add_argument("--seed0", type=int, default=0, help="the first seed (choose a checkpoint on seeds apart from "
                                                        "the ones it is reported on)")
    ap.add_argument("--planner", default="dstar")
    ap.add_argument("--protocol", default="unknown", choices=list(PROTOCOLS),
                    help="unknown: OGBench's (a fresh run, map unknown, per task and seed); incremental: InK's "
                         "(the five tasks in order in one run per seed, the map carried over)")
    ap.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="more ink.run overrides for every run")
    ap.add_argument("--out", help="the rows as JSON")


def main(args: argparse.Namespace) -> list[dict[str, Any]]:
    from tqdm import tqdm

    from ink.output import write_text

    with tqdm(total=len(args.mazes) * len(TASKS) * args.seeds, desc="OGBench episodes", unit="run") as bar:
        rows = evaluate(args.mazes, args.body, args.seeds, args.planner, list(args.set), bar, args.protocol, args.seed0)
    print(format_table(rows, args.body, args.protocol))
    if args.out:
        write_text(args.out, json.dumps(rows, indent=1))
    return rows
