"""InK on continuous mazes: samples to a goal from no prior map, and after N goals of experience.

    python -m ink.bench continuous --env pointenv --layouts four_rooms medium hard --seeds 5 --pairs 10 --goals 75
    python -m ink.bench continuous --env antmaze --layouts u --planner dstar bwts --seeds 10 --pairs 1 --goals 0 \
        --start 0 0 --goal 0 2

For each layout, seed and start-goal pair, one ``python -m ink.run`` run built through
:mod:`ink.build` from ``conf/``: the pair with an empty knowledge map (the "first goal"), then
``--goals`` random goals keeping the map, then the same pair again (``revisit=true``: "after N
goals"). Run ``i`` of pair ``p`` has ``seed = 1000 * i + p``; every run's exact command is in the
row's ``runs`` (and ``--traces DIR`` writes its trace). Prints mean +- std samples beside the
paper's InK-D* figures.

``--launcher joblib|ray|submitit_slurm`` runs the same runs as the jobs of one Hydra multirun (the
``ink_list`` sweeper in ``hydra_plugins/``) and reads each job's trace back, so the rows are the
same; ``--launcher-set`` passes the launcher's options, e.g.

    python -m ink.bench continuous --launcher joblib --launcher-set hydra.launcher.n_jobs=8 ...
    python -m ink.bench continuous --launcher ray --launcher-set +hydra.launcher.ray.init.address=HEAD:6379 ...
    python -m ink.bench continuous --launcher submitit_slurm --launcher-set hydra.launcher.partition=P ...
"""

from __future__ import annotations

import argparse
import json
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ink.bench import at_least_one, at_least_zero
from ink.config import ConfigError, group_option_names
from ink.bench.symbolic import any_planner, takes_prior
from ink.build import build
from ink.compose import command, compose, list_sweep, parse_overrides
from ink.envs.layouts import load_layout
from ink.loop.agent import GoalResult
from ink.loop.outcome import Outcome

PAPER_FIRST = {"four_rooms": 64.9, "medium": 147.8, "hard": 208.9}  # InK-D*, from scratch
PAPER_AFTER = {"four_rooms": 31.3, "medium": 40.4, "hard": 58.2}  # InK-D*, after 75 goals
PAPER_INK_75 = {"four_rooms": 2936, "medium": 3095, "hard": 4651}  # InK-D*, the 75 goals together
PAPER_RGL = {"four_rooms": 2080, "medium": 10412, "hard": 17456}  # RGL (non-InK), from scratch
PAPER_RGL_AFTER = {"four_rooms": 40.1, "medium": 48.3, "hard": 69.8}  # RGL, after training
PAPER_RGL_TRAIN = {"four_rooms": 100_000, "medium": 150_000, "hard": 300_000}  # RGL, full training
PAPER_W3 = {"bwts": 45.97, "dstar": 87.70}  # the resized mazes, mean over its 10 pairs: InK-BWTS with W_3, InK-D*
NON_INK = {"fullgraph", "sorb"}
PAPER_ANT = {"dstar": 1507, "bwts": 1134}


def pairs(layout: str, n: int, fixed: tuple[tuple[int, int], tuple[int, int]] | None,
          prior: str | None = None, min_distance: int = 0) -> list[tuple]:
    """``n`` random start-goal pairs of distinct free maze cells (numpy seed 0), at least
    ``min_distance`` cells apart along the maze's shortest path, or the fixed one; with a prior
    belief set, cells free in every world of it, connected in each and at least half the grid's
    side apart in each."""
    if fixed is not None:
        return [fixed] * n
    rng = np.random.default_rng(0)
    if prior is None:
        from ink.core.search import UNREACHABLE, distance_field

        maze = load_layout(layout)
        free = maze.free_cells()
        fields = {g: distance_field(maze.walls, g) for g in free} if min_distance else {}
        farthest = max((int(f[f < UNREACHABLE].max()) for f in fields.values()), default=0)
        if min_distance > farthest:
            raise ConfigError(f"--min-distance {min_distance}: no two free cells of {layout} are that far apart along "
                              f"the maze (the farthest are {farthest} cells apart)")
        out_pairs: list[tuple] = []
        while len(out_pairs) < n:
            s, g = (free[i] for i in rng.choice(len(free), 2, replace=False))
            if not min_distance or fields[g][s[1], s[0]] >= min_distance:
                out_pairs.append((s, g))
        return out_pairs
    from ink.envs.priors import named_belief
    from ink.core.search import UNREACHABLE

    belief = named_belief(prior)
    ys, xs = np.nonzero(~belief.walls.any(0))
    free = [(int(x), int(y)) for x, y in zip(xs, ys)]
    out: list[tuple] = []
    while len(out) < n:
        s, g = (free[i] for i in rng.choice(len(free), 2, replace=False))
        d = belief.goal_distances(g)[:, s[1], s[0]]
        if (d < UNREACHABLE).all() and d.min() >= belief.shape[0] // 2:  # far enough apart to need a plan
            out.append((s, g))
    return out


def run_overrides(env: str, layout: str, planner: str, start: tuple[int, int], goal: tuple[int, int], seed: int,
                  goals: int, extra: list[str]) -> list[str]:
    return [f"env={env}", f"env.layout={layout}", f"planner={planner}", f"env.start=[{start[0]},{start[1]}]",
            f"env.goal=[{goal[0]},{goal[1]}]", f"seed={seed}", f"goals={goals + 1}", f"revisit={str(goals > 0).lower()}",
            *extra]


def with_prior(layout: str, planner: str, extra: list[str], prior: str | None) -> tuple[str, list[str]]:
    """The layout and overrides of a row with a prior belief set: the maze resized to the prior's
    grid for every planner (``LAYOUT@12``), the prior itself for the planners that take one."""
    if prior is None:
        return layout, extra
    return f"{layout}@12", [*extra, f"planner.belief={prior}"] if takes_prior(planner, extra) else extra


@dataclass
class RunResult:
    """What a bench row needs of one run."""

    goals: list[GoalResult]
    explored: int  # the non-InK protocol's phase 1: samples of decisions marked ``explore``
    lowlevel: str
    lowest_up: float | None = None  # the ant: the lowest z of its torso's up axis (below 0: it was past its side)
    falls: int = 0  # the monitor's ``fell`` events (the righting policy took the body)
    righted: int = 0  # ... and its ``righted`` events (the ant stood up again)


class _Tally:
    """Reads a run's subgoal records as they are emitted (or from its trace) for :class:`RunResult`."""

    def __init__(self) -> None:
        self.explored, self.lowest_up = 0, None
        self.falls = self.righted = 0

    def __call__(self, msg: Any) -> None:
        from ink.trace.messages import Event, Subgoal

        if not isinstance(msg, Subgoal):
            return
        self.falls += sum(e.kind == Event.FELL for e in msg.events)
        self.righted += sum(e.kind == Event.RIGHTED for e in msg.events)
        if msg.strategy == "explore":
            self.explored += msg.samples
        if msg.orientation:
            from ink.envs.mujoco import torso_up_z

            low = float(np.min(torso_up_z(np.reshape(msg.orientation, (-1, 4)))))
            self.lowest_up = low if self.lowest_up is None else min(self.lowest_up, low)


def one_run(overrides: list[str], trace: Path | None = None) -> RunResult:
    """One run exactly as ``python -m ink.run OVERRIDES`` makes it (with its trace, if asked)."""
    from ink.record import execute, record

    cfg = compose(overrides)
    tally = _Tally()
    results = record(cfg, trace, tally)[1] if trace is not None else execute(build(cfg), tally)
    return RunResult(results, tally.explored, str(cfg.lowlevel.name), tally.lowest_up, tally.falls, tally.righted)


def run_floor(overrides: list[str]) -> int | None:
    """The physical floor of the point-env run ``python -m ink.run OVERRIDES`` (:func:`floor_of`)."""
    cfg = compose(overrides)
    return floor_of(cfg, tuple(cfg.env.start), tuple(cfg.env.goal))


def floor_of(cfg: Any, start: tuple[int, int], goal: tuple[int, int]) -> int | None:
    """The physical floor of a point-env run of config ``cfg`` from ``start`` to ``goal``
    (knowledge cells; :mod:`ink.envs.floor`): the fewest steps a perfect controller takes from the
    start's centre to within the executor's radius (``lowlevel.radius``) of the goal's; ``None`` on
    the other envs (their dynamics have no such bound here)."""
    from ink.envs.abstraction import Abstraction
    from ink.core.chebyshev import chebyshev_length
    from ink.envs.floor import floor_steps

    if cfg.env.name != "pointenv":
        return None
    layout = load_layout(str(cfg.env.layout))
    ab = Abstraction(layout.shape, float(cfg.env.resize), (0.0, 0.0), int(cfg.env.resolution))
    length = chebyshev_length(layout.walls, int(cfg.env.resize), tuple(ab.center(start)), tuple(ab.center(goal)),
                              per_unit=2 * int(cfg.env.resolution))
    return floor_steps(length, float(cfg.lowlevel.radius) * ab.cell_size)


def plan_layout(env_name: str, layout: str, planner: str, seeds: int, n_pairs: int, goals: int,
                extra: list[str], fixed: tuple[tuple[int, int], tuple[int, int]] | None = None,
                traces: Path | None = None, prior: str | None = None, seed0: int = 0,
                min_distance: int = 0) -> list[dict[str, Any]]:
    """The runs of one row: their ``python -m ink.run`` overrides (run i of pair p has seed
    ``seed0 + 1000 i + p``) and trace paths. With a ``prior`` (``w3``), every planner runs on the
    layout resized to the prior's grid (``LAYOUT@12``), on pairs valid in every world of it, and
    BWTS gets the prior (``planner.belief``)."""
    layout_name, extra = with_prior(layout, planner, extra, prior)
    return [{"overrides": run_overrides(env_name, layout_name, planner, s, g, seed0 + 1000 * i + p, goals, extra),
             "trace": traces / f"{env_name}-{layout}-{planner}-{i}-{p}.mcap" if traces is not None else None}
            for i in range(seeds) for p, (s, g) in enumerate(pairs(layout, n_pairs, fixed, prior, min_distance))]


def run_layout(env_name: str, layout: str, planner: str, seeds: int, n_pairs: int, goals: int,
               extra: list[str], fixed: tuple[tuple[int, int], tuple[int, int]] | None = None,
               traces: Path | None = None, progress: Any = None, prior: str | None = None,
               seed0: int = 0, min_distance: int = 0) -> dict[str, Any]:
    """One row, its runs made here one after another (:func:`plan_layout`, :func:`one_run`)."""
    planned = plan_layout(env_name, layout, planner, seeds, n_pairs, goals, extra, fixed, traces, prior, seed0,
                          min_distance)
    done = []
    for run in planned:
        done.append(one_run(run["overrides"], run["trace"]))
        if progress is not None:
            progress.update(1)
    return assemble_row(env_name, layout, planner, goals, prior, extra, planned, done)


def assemble_row(env_name: str, layout: str, planner: str, goals: int, prior: str | None, extra: list[str],
                 planned: list[dict[str, Any]], done: list[RunResult]) -> dict[str, Any]:
    """A row from its planned runs and what each gave (goal results, exploration samples, low level)."""
    first, first_reached, after, seconds, runs, training = [], [], [], [], [], []
    outcomes: dict[str, int] = {}
    lowlevel = ""
    cfg = compose(planned[0]["overrides"]) if planned else None  # the row's runs differ only in pair and seed
    floors, first_floors, after_floors = [], [], []  # the physical floor of each run's pair (point env)
    for run, res in zip(planned, done):
        results, explored, lowlevel = res.goals, res.explored, res.lowlevel
        training.append(explored)
        r = results[0]
        floor = floor_of(cfg, tuple(r.start), tuple(r.goal)) if r.outcome != Outcome.ERROR else None
        floors.append(floor)
        seconds.append(r.seconds)
        first.append(r.samples)
        if r.reached:
            first_reached.append(r.samples)
        outcomes[r.outcome] = outcomes.get(r.outcome, 0) + 1
        revisit = results[-1] if goals and len(results) == goals + 2 else None
        if revisit is not None:
            after.append(revisit.samples)
            after_floors.append(floor)
        if r.reached:
            first_floors.append(floor)
        trace = run["trace"]
        runs.append({"command": command(run["overrides"]), "outcome": r.outcome, "first_goal_samples": r.samples,
                     "after_goals_samples": revisit.samples if revisit else None,
                     "training_samples": explored, "goal_samples": [g.samples for g in results],
                     "floor": floor, "lowest_up": res.lowest_up, "falls": res.falls, "righted": res.righted,
                     "trace": str(trace) if trace is not None else None})
    return {"env": env_name, "layout": layout, "planner": planner, "lowlevel": lowlevel, "runs": len(first),
            "reached_first": len(first_reached), "outcomes_first": outcomes, "first_goal_samples_mean": float(np.mean(first)),
            "first_goal_samples_std": float(np.std(first)),
            "reached_samples_mean": float(np.mean(first_reached)) if first_reached else None,
            "reached_samples_std": float(np.std(first_reached)) if first_reached else None,
            "after_goals_samples_mean": float(np.mean(after)) if after else None,
            "after_goals_samples_std": float(np.std(after)) if after else None, "goals": goals,
            "after_goals_runs": len(after),  # runs that reached every goal and so have an "after N goals" figure
            "seconds_per_first_goal": float(np.mean(seconds)),
            # the physical floor (point env, ink.envs.floor): its mean over the row's runs, and each figure's
            # ratio of means to it over the runs that figure averages (None off the point env)
            "floor_mean": _mean_or_none(floors),
            "reached_floor_ratio": _ratio(first_reached, first_floors),
            "after_goals_floor_ratio": _ratio(after, after_floors),
            "prior": prior,
            "training_samples_mean": float(np.mean(training)) if planner in NON_INK else None,
            "paper_first": (PAPER_W3.get(planner) if prior is not None
                            else (PAPER_RGL if planner in NON_INK else PAPER_FIRST).get(layout) if env_name == "pointenv"
                            else PAPER_ANT.get(planner) if env_name == "antmaze" and layout == "u" else None),
            "paper_after": ((PAPER_RGL_AFTER if planner in NON_INK else PAPER_AFTER).get(layout)
                            if env_name == "pointenv" else None),
            # RGL's full training, or InK-D*'s samples over the whole goal sequence
            "paper_training": ((PAPER_RGL_TRAIN if planner in NON_INK else PAPER_INK_75).get(layout)
                               if env_name == "pointenv" and prior is None else None),
            "overrides": extra, "run_details": runs}


def _mean_or_none(values: list[int | None]) -> float | None:
    return float(np.mean(values)) if values and all(v is not None for v in values) else None


def _ratio(samples: list[int], floors: list[int | None]) -> float | None:
    """Mean samples over the mean floor of the same runs (None without a floor or a run)."""
    f = _mean_or_none(floors)
    return float(np.mean(samples)) / f if f else None


def sweep_runs(overrides: list[list[str]], launcher: str, launcher_set: list[str],
               directory: Path) -> list[RunResult]:
    """Every run as one job of a Hydra multirun through ``hydra/launcher=LAUNCHER`` (the
    ``ink_list`` sweeper launches exactly these override lists), read back from each job's trace."""
    import subprocess

    directory.mkdir(parents=True, exist_ok=True)
    cmd = list_sweep("ink.run", overrides, directory / "runs.json", launcher, launcher_set, directory / "multirun",
                     f"logs_dir={directory}")
    print("sweep:", command(["-m", *cmd[4:]]), flush=True)
    code = subprocess.run(cmd).returncode  # the launcher's own progress and each job's summary go to the console
    if code not in (0, 1):  # 1: some job did not reach every goal (each job's trace tells)
        raise SystemExit(f"the sweep failed (exit {code}); its output is above")
    return [results_from_trace(directory / "multirun" / str(i) / "trace.mcap", o) for i, o in enumerate(overrides)]


def results_from_trace(path: Path, overrides: list[str]) -> RunResult:
    """What :func:`one_run` returns, read from a run's trace. A job that left no trace counts as
    one ``error`` goal."""
    from ink.trace import read_trace
    from ink.trace.messages import EpisodeMsg, Subgoal

    lowlevel = str(compose(overrides).lowlevel.name)
    crashed = [GoalResult((0, 0), (0, 0), Outcome.ERROR, 0, 0, 0.0, 0.0)]
    if not path.is_file():
        return RunResult(crashed, 0, lowlevel)
    trace = read_trace(path)
    ends = [m for m in trace.on(EpisodeMsg.channel) if m.outcome != Outcome.RUNNING]
    tally = _Tally()
    for m in trace.on(Subgoal.channel):
        tally(m)
    results = [GoalResult(tuple(m.start), tuple(m.goal), m.outcome, m.steps, m.samples, m.seconds, 0.0) for m in ends]
    return RunResult(results or crashed, tally.explored, lowlevel, tally.lowest_up, tally.falls, tally.righted)


def paired_lines(rows: list[dict[str, Any]]) -> list[str]:
    """Each planner after the first against the first, on each layout, run by run: run i of both
    rows has the same seed and pair (:func:`plan_layout`), so the ant's own spread cancels. Pairs
    are the runs both reached (samples to the first goal); each row gains ``paired_with``."""
    from ink.bench.paired import paired_difference

    lines = []
    for r in rows:
        base = next(b for b in rows if b["layout"] == r["layout"])
        if base is r:
            continue
        both = [(c["first_goal_samples"], b["first_goal_samples"]) for c, b in zip(r["run_details"], base["run_details"])
                if c["outcome"] == b["outcome"] == Outcome.REACHED]
        if len(both) < 2:
            continue
        p = paired_difference(*map(np.array, zip(*both)))
        r["paired_with"] = {"planner": base["planner"], "metric": "first_goal_samples", **p}
        lo, hi = p["relative_ci"]
        lines.append(f"{r['planner']} vs {base['planner']} ({r['env']} {r['layout']}, {p['pairs']} of {r['runs']} runs "
                     f"paired, both reached): samples to the first goal {1 + p['relative']:.3f}x [{1 + lo:.3f}, "
                     f"{1 + hi:.3f}] of {base['planner']}'s, mean difference {p['difference']:+.1f} "
                     f"[{p['difference_ci'][0]:+.1f}, {p['difference_ci'][1]:+.1f}] ({p['candidate_mean']:.1f} vs "
                     f"{p['base_mean']:.1f}); fewer on {p['lower']}, more on {p['higher']}, equal on {p['equal']} "
                     f"(sign test p = {p['sign_test_p']:.3f}; 95% bootstrap intervals)")
    return lines


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--env", default="pointenv", choices=["pointenv", "pointmaze", "antmaze"])
    ap.add_argument("--layouts", nargs="+", default=["four_rooms", "medium", "hard"])
    ap.add_argument("--planner", nargs="+", default=["dstar"], type=any_planner, metavar="PLANNER",
                    help="registered planners (sorb and fullgraph included) or module:Class paths")
    ap.add_argument("--lowlevel", choices=group_option_names("lowlevel"), help="default: the env's (conf/)")
    ap.add_argument("--seeds", type=at_least_one, default=5, help="runs per pair, seeds 1000 i + pair")
    ap.add_argument("--pairs", type=at_least_one, default=10, help="random start-goal pairs")
    ap.add_argument("--goals", type=at_least_zero, default=75, help="random goals of experience before the repeat")
    ap.add_argument("--set", action="append", default=[], metavar="[PLANNER.]KEY=VALUE",
                    help="a Hydra override: bwts.iterations=500 for one planner's runs, env.noise=0.2 for all")
    ap.add_argument("--min-distance", type=int, default=0, help="random pairs at least this many cells apart along the maze")
    ap.add_argument("--start", type=int, nargs=2, metavar=("X", "Y"), help="fixed start cell (with --goal)")
    ap.add_argument("--goal", type=int, nargs=2, metavar=("X", "Y"), help="fixed goal cell (with --start)")
    ap.add_argument("--step-cap", type=int, default=None, help="subgoals per goal before it fails (default 10 x cells)")
    ap.add_argument("--checkpoint", help="low-level checkpoint name or path (default: the env's shipped one)")
    ap.add_argument("--traces", type=Path, help="write every run's trace into this directory")
    ap.add_argument("--prior", choices=["w3"], help="InK-BWTS with this prior belief set (the paper's W_3): every "
                                                    "planner runs on the mazes resized to its grid, on pairs valid in all")
    ap.add_argument("--launcher", help="run every run as a job of one Hydra multirun through this launcher (joblib, "
                                       "ray, submitit_slurm; its extra installed): the same rows, read from the traces")
    ap.add_argument("--launcher-set", action="append", default=[], metavar="KEY=VALUE",
                    help="a launcher override, e.g. hydra.launcher.n_jobs=8 or +hydra.launcher.ray.init.address=HOST:6379")
    ap.add_argument("--out")
    ap.add_argument("--plot", help="a PNG: cumulative samples over the goal sequence per layout (InK vs non-InK), "
                                   "and the from-scratch samples")


def plot(rows: list[dict[str, Any]], path: str) -> None:
    """The paper's Fig. 3 (cumulative samples over the goal sequence, one panel per layout, mean over
    runs) and a bar chart of the samples to the first goal from scratch."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    layouts = list(dict.fromkeys(r["layout"] for r in rows))
    fig, axes = plt.subplots(1, len(layouts) + 1, figsize=(4.2 * (len(layouts) + 1), 3.6), squeeze=False)
    for ax, layout in zip(axes[0], layouts):
        for r in (r for r in rows if r["layout"] == layout):
            seqs = [d["goal_samples"] for d in r["run_details"]]
            n = min(len(s) for s in seqs)
            curve = np.cumsum(np.mean([s[:n] for s in seqs], axis=0))
            label = r.get("label") or ("non-InK " if r["planner"] in NON_INK else "InK-") + r["planner"]
            if n < max(len(s) for s in seqs):  # the mean is over every run, so it stops where the first run stopped
                label += f" (a run stopped at goal {n})"
            ax.plot(np.arange(1, n + 1), curve, label=label, marker="x" if n < max(len(s) for s in seqs) else None,
                    markevery=[n - 1])
        ax.set_yscale("log")
        ax.set_title(layout)
        ax.set_xlabel("goals reached")
        ax.set_ylabel("cumulative samples (mean)")
        ax.legend(fontsize=8)
    bar = axes[0][-1]
    planners = list(dict.fromkeys(r["planner"] for r in rows))
    width = 0.8 / len(planners)
    for i, p in enumerate(planners):
        vals = [next((r["first_goal_samples_mean"] for r in rows if r["layout"] == lay and r["planner"] == p), 0)
                for lay in layouts]
        bar.bar(np.arange(len(layouts)) + i * width, vals, width, label=p)
    bar.set_xticks(np.arange(len(layouts)) + width * (len(planners) - 1) / 2, layouts)
    bar.set_yscale("log")
    bar.set_ylabel("samples to the first goal, from scratch")
    bar.legend(fontsize=8)
    fig.tight_layout()
    from ink.output import save_figure

    save_figure(fig, path)


def main(args: argparse.Namespace) -> list[dict[str, Any]]:
    """The bench as a user runs it: check the flags, plan every row's runs, run them (inline or as
    one Hydra multirun), print the table, write --out, --plot and --traces. (About 70 lines: the
    bench's steps in the order it takes them, as a CleanRL script reads.)"""
    from tqdm import tqdm

    if args.prior and args.min_distance:
        raise ConfigError("--min-distance does not apply with --prior (its pairs are half the grid apart in every "
                         "world); drop one of them")
    per_planner = parse_overrides(args.set, args.planner)
    common = [f"lowlevel={args.lowlevel}"] if args.lowlevel else []
    if args.step_cap is not None:
        common.append(f"step_cap={args.step_cap}")
    if args.checkpoint:
        common.append(f"lowlevel.checkpoint={args.checkpoint}")
    if bool(args.start) != bool(args.goal):
        raise ConfigError(f"{'--start' if args.start else '--goal'} without {'--goal' if args.start else '--start'}: "
                         "a fixed pair needs both (leave both out for random pairs)")
    fixed = (tuple(args.start), tuple(args.goal)) if args.start and args.goal else None
    if args.traces is not None:
        args.traces.mkdir(parents=True, exist_ok=True)
    for lay in args.layouts if args.min_distance and fixed is None else []:  # an unreachable distance, here
        pairs(lay, 1, None, min_distance=args.min_distance)
    for p in args.planner:  # a bad option fails here, in one line
        s, g = pairs(args.layouts[0], 1, fixed, args.prior)[0]
        lay, extra = with_prior(args.layouts[0], p, common + per_planner[p], args.prior)
        build(compose(run_overrides(args.env, lay, p, s, g, 0, 0, extra)))
    rows = []
    jobs = [(p, lay) for p in args.planner for lay in args.layouts]
    if args.launcher:  # one multirun for every row's runs; the traces are the jobs' own
        import time

        planned = {(p, lay): plan_layout(args.env, lay, p, args.seeds, args.pairs, args.goals, common + per_planner[p],
                                         fixed, args.traces, args.prior, min_distance=args.min_distance)
                   for p, lay in jobs}
        flat = [run for p, lay in jobs for run in planned[(p, lay)]]
        where = Path("logs") / "bench" / time.strftime("%Y-%m-%d_%H-%M-%S")
        done = iter(sweep_runs([r["overrides"] for r in flat], args.launcher, args.launcher_set, where))
        for i, run in enumerate(flat):
            job_trace = where / "multirun" / str(i) / "trace.mcap"
            if run["trace"] is not None and job_trace.is_file():
                shutil.copyfile(job_trace, run["trace"])
            else:
                run["trace"] = job_trace
        for p, lay in jobs:
            got = [next(done) for _ in planned[(p, lay)]]
            rows.append(assemble_row(args.env, lay, p, args.goals, args.prior, common + per_planner[p],
                                     planned[(p, lay)], got))
    else:
        with tqdm(total=len(jobs) * args.seeds * args.pairs, desc="InK runs", unit="run") as bar:
            for p, lay in jobs:
                rows.append(run_layout(args.env, lay, p, args.seeds, args.pairs, args.goals, common + per_planner[p],
                                       fixed, args.traces, bar, args.prior, min_distance=args.min_distance))
    head = (f"{'planner':<8} {'layout':<11} {'runs':>4} {'reached':>7} {'first goal':>16} {'(reached only)':>16} "
            f"{'paper':>7} {'after N goals':>15} {'paper':>6} {'floor':>6} {'x floor':>11}")
    print(head)
    print("-" * len(head))
    for r in rows:
        after = ("-" if not r["goals"] else "none" if r["after_goals_samples_mean"] is None else
                 f"{r['after_goals_samples_mean']:.1f} +- {r['after_goals_samples_std']:.1f}"
                 + (f" ({r['after_goals_runs']}/{r['runs']})" if r["after_goals_runs"] < r["runs"] else ""))
        pf = f"{r['paper_first']}" if r["paper_first"] is not None else "-"
        fl = f"{r['floor_mean']:.1f}" if r["floor_mean"] is not None else "-"
        ratios = "/".join(f"{x:.2f}" if x is not None else "-" for x in (r["reached_floor_ratio"], r["after_goals_floor_ratio"]))
        ratios = "-" if r["floor_mean"] is None else ratios
        pa = f"{r['paper_after']}" if r["paper_after"] is not None else "-"
        only = (f"{r['reached_samples_mean']:.1f} +- {r['reached_samples_std']:.1f}"
                if r["reached_samples_mean"] is not None else "-")
        print(f"{r['planner']:<8} {r['layout']:<11} {r['runs']:>4} {r['reached_first']:>7} "
              f"{r['first_goal_samples_mean']:>7.1f} +- {r['first_goal_samples_std']:<6.1f} {only:>16} {pf:>7} "
              f"{after:>15} {pa:>6} {fl:>6} {ratios:>11}")
    for r in rows:
        if r["training_samples_mean"] is not None:
            print(f"{r['planner']} {r['layout']}: exploration (phase 1) {r['training_samples_mean']:.1f} samples")
    if args.env == "pointenv":
        print("paper, RGL from scratch (samples):", PAPER_RGL, "after training:", PAPER_RGL_AFTER)
        print("floor: the fewest steps a perfect controller could take for each run's pair (ink/envs/floor.py), mean "
              "over the runs; x floor: the reached first goals' and the after-N-goals' mean samples over it")
    for line in paired_lines(rows):
        print(line)
    if args.plot:
        plot(rows, args.plot)
        print(f"wrote {args.plot}")
    if args.out:
        with open(args.out, "w") as f:
            json.dump(rows, f, indent=2)
        print(f"wrote {args.out}")
    return rows
