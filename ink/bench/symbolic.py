"""Symbolic planner table: expected steps over W_h / W_v / W_hv, beside the paper's values.

    python -m ink.bench symbolic --planner dstar bwts bamcp --worlds h v hv --seeds 10 --jobs 2

Each run is one world of the set, built through :mod:`ink.build` from ``conf/`` exactly as
``python -m ink.run planner=P [planner.belief=SET] seed=S env.world=WORLD`` builds it (the row's
``command``), so the bench and ``ink.run`` share every default; ``--set`` adds Hydra overrides.
"""

from __future__ import annotations

import argparse
import json
import shlex
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ink.bench import at_least_one, writable_dir
from ink.build import Seeds, build_planner
from ink.compose import command, compose, parse_overrides
from ink.config import validate
from ink.envs.priors import named_belief
from ink.loop.evaluate import evaluate
from ink.loop.outcome import Outcome

#: The paper's Tables 1 and 4 (expected steps), keyed by (planner label, worlds).
PAPER: dict[tuple[str, str], float] = {
    ("dstar", "h"): 24.56, ("dstar", "v"): 23.19, ("dstar", "hv"): 23.88,
    ("bwts", "h"): 21.22, ("bwts", "v"): 21.22, ("bwts", "hv"): 23.36,
    ("bamcp(0.6)", "h"): 28.42, ("bamcp(0.6)", "v"): 28.89, ("bamcp(0.6)", "hv"): 40.42,
    ("bamcp(1.0)", "h"): 49.61, ("bamcp(1.0)", "v"): 54.76, ("bamcp(1.0)", "hv"): 50.81,
    ("bamcp(0.9)", "h"): 45.85, ("bamcp(0.9)", "v"): 50.55, ("bamcp(0.9)", "hv"): 50.70,
}
DETERMINISTIC = {"astar", "dstar", "exact"}
def takes_prior(planner: str, extra: Sequence[str] = ()) -> bool:
    """Whether a planner plans over the world set itself: its schema has a ``belief`` field
    (BWTS, the exact solver, a plug-in that declares one), and, for BAMCP, whose belief is
    optional, when ``extra`` (its overrides) sets ``planner.transitions=worlds``."""
    from ink.config import field_names, schemas
    from ink.plugins import find

    schema = schemas("planner").get(planner) or find(planner).plugin.schema
    fields = field_names(schema) or []
    if "belief" not in fields:
        return False
    return "transitions" not in fields or "planner.transitions=worlds" in extra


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
    command: str  # re-runs one run of this row: fill in {seed} and {world} (a label of the world set)
    runs: list[dict[str, Any]]  # every run: seed, world label, steps, outcome


def _label(planner: str, prior: float | None) -> str:
    return f"bamcp({prior})" if planner == "bamcp" else planner


def run_overrides(planner: str, worlds: str, start: tuple[int, int], goal: tuple[int, int],
                  extra: list[str]) -> list[str]:
    """The ``python -m ink.run`` overrides of this bench's runs, less ``seed`` and ``env.world``: a
    planner that takes a prior gets the world set as its ``planner.belief``."""
    out = [f"planner={planner}", "env=grid", f"env.start=[{start[0]},{start[1]}]", f"env.goal=[{goal[0]},{goal[1]}]"]
    if takes_prior(planner, extra):
        out.append(f"planner.belief={worlds}")
    return out + list(extra)


def _one(args: tuple[str, str, int, tuple[int, int], tuple[int, int], list[str]]) -> tuple[float, float, list, int, float | None]:
    planner_name, worlds, seed, start, goal, extra = args
    overrides = run_overrides(planner_name, worlds, start, goal, extra) + [f"seed={seed}"]
    rc = validate(compose(overrides))
    belief = named_belief(worlds, start=start, goal=goal)
    planner = build_planner(rc.planner, "grid", belief.shape, start, goal, Seeds.of(seed).planner)
    t0 = time.perf_counter()
    ev = evaluate(planner, belief, start, goal, step_cap=rc.step_cap)
    seconds = time.perf_counter() - t0
    runs = [{"seed": seed, "world": w.label, "steps": w.steps, "outcome": w.outcome} for w in ev.worlds]
    return ev.mean_steps, seconds / len(belief), runs, len(belief), getattr(rc.planner, "prior", None)


def run(planners: list[str], worlds: list[str], seeds: int, jobs: int, start: tuple[int, int],
        goal: tuple[int, int], overrides: dict[str, list[str]] | None = None, progress: bool = True) -> list[Row]:
    """Every planner on every world set; ``overrides[planner]`` are Hydra overrides for its runs."""
    overrides = overrides or {}
    tasks, keys = [], []
    for p in planners:
        n_seeds = 1 if p in DETERMINISTIC else seeds
        for w in worlds:
            for s in range(n_seeds):
                tasks.append((p, w, s, start, goal, overrides.get(p, [])))
                keys.append((p, w))
    if jobs > 1:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            results = _progress(pool.map(_one, tasks), len(tasks), progress)
    else:
        results = _progress(map(_one, tasks), len(tasks), progress)
    grouped: dict[tuple[str, str], list] = {}
    for key, res in zip(keys, results):
        grouped.setdefault(key, []).append(res)
    rows = []
    for (p, w), res in grouped.items():
        means = np.array([r[0] for r in res])
        label = _label(p, res[0][4])
        runs = [run for r in res for run in r[2]]
        template = command(run_overrides(p, w, start, goal, overrides.get(p, []))) + " seed={seed} env.world={world}"
        rows.append(Row(label, w, res[0][3], float(means.mean()), float(means.std()),
                        float(np.mean([r[1] for r in res])), PAPER.get((label, w)), len(res),
                        sum(run["outcome"] != Outcome.REACHED for run in runs), [float(m) for m in means], template, runs))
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
    for r in rows:
        if r.planner == "exact" and not r.failures:  # the optimal policy acted out in every world
            lines.append(f"C* on W_{r.worlds} = {r.mean_steps:.6f} (the exact policy's mean steps over its {r.n_worlds} worlds)")
    return "\n".join(lines)


#: the planners this bench runs: those that plan on the knowledge map (SoRB plans over its replay buffer)
def map_planner(name: str) -> str:
    """argparse's type of ``--planner`` on the symbolic grids: a registered map planner (a
    plug-in's too) or a module:Class path."""
    return _planner_arg(name, maps_only=True)


def any_planner(name: str) -> str:
    """argparse's type of ``--planner`` on the continuous mazes: any registered planner, those with
    their own loop (SoRB) too, or a module:Class path."""
    return _planner_arg(name, maps_only=False)


def _planner_arg(name: str, maps_only: bool) -> str:
    from ink.plugins import PluginError, is_map_planner, map_planners, registered

    try:
        if is_map_planner(name) or (not maps_only and name in registered()):
            return name
    except PluginError as exc:  # a module:Class path that does not import
        raise argparse.ArgumentTypeError(str(exc)) from None
    names = map_planners() if maps_only else sorted(registered())
    raise argparse.ArgumentTypeError(f"{name!r} is not a {'map ' if maps_only else ''}planner; choose from "
                                     f"{', '.join(names)} or give a module:Class path")



def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--planner", nargs="+", default=["dstar"], type=map_planner, metavar="PLANNER",
                    help="planners to compare: the registered map planners (python -m ink.run --help lists them) "
                         "or module:Class paths")
    ap.add_argument("--worlds", nargs="+", default=["h", "v", "hv"], choices=["h", "v", "hv"])
    ap.add_argument("--seeds", type=at_least_one, default=1, help="seeds for stochastic planners (mean +- std over seeds)")
    ap.add_argument("--jobs", type=at_least_one, default=1, help="worker processes")
    ap.add_argument("--start", type=int, nargs=2, default=[0, 0], metavar=("X", "Y"))
    ap.add_argument("--goal", type=int, nargs=2, default=[9, 9], metavar=("X", "Y"))
    ap.add_argument("--set", action="append", default=[], metavar="PLANNER.KEY=VALUE",
                    help="a Hydra override for one planner's runs, e.g. bwts.iterations=20000 (becomes "
                         "planner.iterations=20000 for bwts), or KEY=VALUE for every run, e.g. step_cap=500")
    ap.add_argument("--out", help="write the rows as JSON to this file")
    ap.add_argument("--traces", type=Path, help="also write every run's trace into this directory (re-runs each "
                                                "run's command: the runs are deterministic)")


def write_traces(rows: list[Row], directory: Path) -> list[Path]:
    """Every run of ``rows`` as a trace, by running its ``python -m ink.run`` command's config."""
    from tqdm import tqdm

    from ink.record import record

    directory.mkdir(parents=True, exist_ok=True)
    out = []
    runs = [(row, r) for row in rows for r in row.runs]
    for row, r in tqdm(runs, desc="traces", unit="run"):
        overrides = shlex.split(row.command.format(seed=r["seed"], world=r["world"]))[3:]
        path = directory / f"{row.planner}-{row.worlds}-s{r['seed']}-{r['world'].replace(':', '_')}.mcap"
        record(compose(overrides), path)
        out.append(path)
    return out


def main(args: argparse.Namespace) -> list[Row]:
    from ink.config import ConfigError

    h, w = named_belief(args.worlds[0]).shape
    if list(args.start) == list(args.goal):
        raise ConfigError(f"--start {args.start[0]} {args.start[1]} --goal {args.goal[0]} {args.goal[1]}: the same cell; "
                          "a goal at the start takes 0 steps (the default is 0 0 -> 9 9)")
    for flag, cell in (("--start", args.start), ("--goal", args.goal)):
        if not (0 <= cell[0] < w and 0 <= cell[1] < h):
            raise ConfigError(f"{flag} {cell[0]} {cell[1]}: outside the {w}x{h} grid of the world sets "
                              f"(cells are X Y from 0 to {w - 1} {h - 1})")
        for worlds in args.worlds:
            walled = int(named_belief(worlds).walls[:, cell[1], cell[0]].sum())
            if walled:
                raise ConfigError(f"{flag} {cell[0]} {cell[1]}: a wall in {walled} of the {len(named_belief(worlds))} "
                                  f"worlds of W_{worlds}; choose a cell free in every world (the default is 0 0 -> 9 9)")
    writable_dir(args.traces, "--traces")
    overrides = parse_overrides(args.set, args.planner)
    for p in args.planner:  # a bad option fails here, in one line, not in a worker
        validate(compose(run_overrides(p, args.worlds[0], tuple(args.start), tuple(args.goal), overrides[p])))
    rows = run(args.planner, args.worlds, args.seeds, args.jobs, tuple(args.start), tuple(args.goal), overrides)
    print(format_table(rows))
    if args.out:
        with open(args.out, "w") as f:
            json.dump([asdict(r) for r in rows], f, indent=2)
        print(f"wrote {args.out}")
    if args.traces:
        print(f"wrote {len(write_traces(rows, args.traces))} traces to {args.traces}")
    return rows
