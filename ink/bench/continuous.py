"""InK on continuous mazes: samples to a goal from no prior map, and after N goals of experience.

    python -m ink.bench continuous --env pointenv --layouts four_rooms medium hard --seeds 5 --pairs 10 --goals 75
    python -m ink.bench continuous --env antmaze --layouts u --planner dstar bwts --seeds 10 --pairs 1 --goals 0 \
        --start 0 0 --goal 0 2

For each layout, low-level seed (the env's noise) and start-goal pair: run the pair with an empty
knowledge map (the "first goal"), then ``--goals`` random goals keeping the map, then the same pair
again ("after N goals"). Prints mean +- std samples beside the paper's InK-D* figures.
"""

from __future__ import annotations

import argparse
import json
import time
from typing import Any

import numpy as np
from omegaconf import OmegaConf

from ink.agent import Agent
from ink.grid import GridMap
from ink.planners import make_planner

PAPER_FIRST = {"four_rooms": 64.9, "medium": 147.8, "hard": 208.9}
PAPER_AFTER = {"four_rooms": 31.3, "medium": 40.4, "hard": 58.2}
PAPER_RGL = {"four_rooms": 2080, "medium": 10412, "hard": 17456}
PAPER_ANT = {"dstar": 1507, "bwts": 1134}


def make_env(env: str, layout: str, lowlevel: str, checkpoint: str | None = None) -> tuple[Any, Any]:
    from ink.run import build_lowlevel, build_maze

    conf = OmegaConf.load(f"{_conf()}/env/{env}.yaml")
    conf.layout = layout
    ll = OmegaConf.load(f"{_conf()}/lowlevel/{lowlevel}.yaml")
    if checkpoint is not None:
        if lowlevel != "policy":
            raise ValueError("--checkpoint needs --lowlevel policy")
        ll.checkpoint = checkpoint
    cfg = OmegaConf.create({"env": conf, "lowlevel": ll})  # resolves ${env.*} as the Hydra run does
    envobj, _, _ = build_maze(conf)
    return envobj, build_lowlevel(cfg)


def planner_options(name: str, overrides: dict[str, Any]) -> dict[str, Any]:
    """The planner's options from ``conf/planner/<name>.yaml`` (as ``python -m ink.run`` uses them), then overrides."""
    conf = OmegaConf.load(f"{_conf()}/planner/{name}.yaml")
    if "seed" in conf:
        conf.seed = 0  # replaced by the low-level seed of each run
    options = OmegaConf.to_container(conf, resolve=True)
    assert isinstance(options, dict)
    options.pop("name")
    if options.get("belief") is not None:
        raise ValueError("the continuous benchmark runs InK planners from no prior map: leave planner.belief null")
    options.update(overrides)
    return options


def _conf() -> str:
    from pathlib import Path

    return str(Path(__file__).resolve().parent.parent.parent / "conf")


def run_layout(env_name: str, layout: str, planner: str, lowlevel: str, seeds: int, pairs: int, goals: int,
               planner_options: dict[str, Any], fixed: tuple[tuple[int, int], tuple[int, int]] | None = None,
               step_cap: int | None = None, checkpoint: str | None = None) -> dict[str, Any]:
    from ink.run import free_cells

    env, ll = make_env(env_name, layout, lowlevel, checkpoint)
    free = free_cells(env)
    rng = np.random.default_rng(0)
    first, first_reached, after, reached, seconds = [], [], [], 0, []
    outcomes: dict[str, int] = {}
    for seed in range(seeds):
        for p in range(pairs):
            s, g = fixed or tuple(free[i] for i in rng.choice(len(free), 2, replace=False))
            knowledge = GridMap.unknown(env.grid_shape)
            seeded = {**planner_options, "seed": seed} if "seed" in planner_options else planner_options
            agent = Agent(env, make_planner(planner, **seeded), ll, knowledge, step_cap=step_cap)
            obs, _ = env.reset(seed=seed * 1000 + p, options={"start": s, "goal": g})
            t0 = time.perf_counter()
            obs, r = agent.run_goal(obs, g)
            seconds.append(time.perf_counter() - t0)
            first.append(r.samples)
            if r.reached:
                first_reached.append(r.samples)
            reached += r.reached
            outcomes[r.outcome] = outcomes.get(r.outcome, 0) + 1
            if goals:
                for _ in range(goals):
                    obs, _ = agent.run_goal(obs, free[rng.integers(len(free))])
                obs, _ = env.reset(options={"start": s, "goal": g})
                obs, r2 = agent.run_goal(obs, g)
                after.append(r2.samples)
    return {"env": env_name, "layout": layout, "planner": planner, "lowlevel": ll.name, "runs": len(first),
            "reached_first": reached, "outcomes_first": outcomes, "first_goal_samples_mean": float(np.mean(first)),
            "first_goal_samples_std": float(np.std(first)),
            "reached_samples_mean": float(np.mean(first_reached)) if first_reached else None,
            "reached_samples_std": float(np.std(first_reached)) if first_reached else None,
            "after_goals_samples_mean": float(np.mean(after)) if after else None,
            "after_goals_samples_std": float(np.std(after)) if after else None, "goals": goals,
            "seconds_per_first_goal": float(np.mean(seconds)),
            "paper_first": PAPER_FIRST.get(layout) if env_name == "pointenv"
            else PAPER_ANT.get(planner) if env_name == "antmaze" and layout == "u" else None,
            "paper_after": PAPER_AFTER.get(layout) if env_name == "pointenv" else None}


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--env", default="pointenv", choices=["pointenv", "pointmaze", "antmaze"])
    ap.add_argument("--layouts", nargs="+", default=["four_rooms", "medium", "hard"])
    ap.add_argument("--planner", nargs="+", default=["dstar"])
    ap.add_argument("--lowlevel", default="policy", choices=["policy", "scripted"])
    ap.add_argument("--seeds", type=int, default=5, help="low-level (env noise) seeds")
    ap.add_argument("--pairs", type=int, default=10, help="random start-goal pairs per seed")
    ap.add_argument("--goals", type=int, default=75, help="random goals of experience before the repeat")
    ap.add_argument("--set", action="append", default=[], metavar="PLANNER.KEY=VALUE")
    ap.add_argument("--start", type=int, nargs=2, metavar=("X", "Y"), help="fixed start cell (with --goal)")
    ap.add_argument("--goal", type=int, nargs=2, metavar=("X", "Y"), help="fixed goal cell (with --start)")
    ap.add_argument("--step-cap", type=int, default=None, help="subgoals per goal before it fails (default 10 x cells)")
    ap.add_argument("--checkpoint", help="low-level checkpoint name or path (default: the env's shipped one)")
    ap.add_argument("--out")


def main(args: argparse.Namespace) -> list[dict[str, Any]]:
    from tqdm import tqdm

    from ink.bench.symbolic import parse_options

    options = parse_options(args.set)
    rows = []
    jobs = [(p, lay) for p in args.planner for lay in args.layouts]
    for p, lay in tqdm(jobs, desc="planner x layout", unit="layout"):
        fixed = (tuple(args.start), tuple(args.goal)) if args.start and args.goal else None
        rows.append(run_layout(args.env, lay, p, args.lowlevel, args.seeds, args.pairs, args.goals,
                               planner_options(p, options.get(p, {})), fixed, args.step_cap, args.checkpoint))
    head = (f"{'planner':<8} {'layout':<11} {'runs':>4} {'reached':>7} {'first goal':>16} {'(reached only)':>16} "
            f"{'paper':>7} {'after N goals':>15} {'paper':>6}")
    print(head)
    print("-" * len(head))
    for r in rows:
        after = f"{r['after_goals_samples_mean']:.1f} +- {r['after_goals_samples_std']:.1f}" if r["goals"] else "-"
        pf = f"{r['paper_first']}" if r["paper_first"] is not None else "-"
        pa = f"{r['paper_after']}" if r["paper_after"] is not None else "-"
        only = (f"{r['reached_samples_mean']:.1f} +- {r['reached_samples_std']:.1f}"
                if r["reached_samples_mean"] is not None else "-")
        print(f"{r['planner']:<8} {r['layout']:<11} {r['runs']:>4} {r['reached_first']:>7} "
              f"{r['first_goal_samples_mean']:>7.1f} +- {r['first_goal_samples_std']:<6.1f} {only:>16} {pf:>7} "
              f"{after:>15} {pa:>6}")
    if args.env == "pointenv":
        print("paper, RGL from scratch (samples):", PAPER_RGL)
    if args.out:
        with open(args.out, "w") as f:
            json.dump(rows, f, indent=2)
        print(f"wrote {args.out}")
    return rows
