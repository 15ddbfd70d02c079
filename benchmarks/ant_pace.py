"""The straight-line pace of an ant checkpoint in OGBench's open arena (issue 49): the target is
kept one cell ahead along a fixed direction (from a random cell toward the arena's middle, as the
InK loop shows a corridor's next cell through ``lowlevel.carrot``), and the way made along it is
timed from step 20 until the body is within 1.2 cells of the arena's edge. Prints units a step
and env steps (samples) a 4-unit cell, and the falls. OGBench's 1000-step limit over a 30-cell
giant task needs well under 33 samples a cell.

    python benchmarks/ant_pace.py ogbench_ant ogbench_ant_stage2 logs/train/og_ant_renew8/snapshots/ppo_00300000.pt
"""
import argparse
import sys
from dataclasses import fields

import numpy as np

from ink.config import TrainConfig
from ink.lowlevel.arenas import ReachArena
from ink.lowlevel.policy import PolicyController

ap = argparse.ArgumentParser()
ap.add_argument("checkpoints", nargs="+", help="names in ink/lowlevel/checkpoints or paths")
ap.add_argument("--episodes", type=int, default=12)
args = ap.parse_args()
names = {f.name for f in fields(TrainConfig)}
for checkpoint in args.checkpoints:
    try:
        actor = PolicyController(checkpoint)
    except (FileNotFoundError, ValueError) as exc:
        sys.exit(f"ant_pace: {exc}")
    trained = {k: (tuple(v) if isinstance(v, list) else v) for k, v in actor.meta["train"].items() if k in names}
    env = ReachArena(TrainConfig(**{**trained, "env": "ogbench_ant", "arena_layouts": (), "seed": 0}))
    paces, falls = [], 0
    for episode in range(args.episodes):
        env.reset(seed=100 + episode)
        start = env.raw[:2].copy()
        toward = (env.low + env.high) / 2 - start
        direction = toward / np.linalg.norm(toward) if np.linalg.norm(toward) > 1e-6 else np.array([1.0, 0.0])
        track = [start]
        for t in range(400):
            p = env.raw[:2]
            if t > 30 and ((p < env.low + 1.2 * env.scale) | (p > env.high - 1.2 * env.scale)).any():
                break
            env.raw = env.env.step(actor.act(env.raw, p + env.scale * direction))[0]
            if env.fell():
                falls += 1
                break
            track.append(env.raw[:2].copy())
        if len(track) > 40:
            paces.append(float(np.dot(track[-1] - track[20], direction)) / (len(track) - 21))
    pace = float(np.mean(paces))
    print(f"{checkpoint}: {pace:.3f} units a step = {env.scale / pace:.1f} samples a cell "
          f"({len(paces)} straight runs of {args.episodes}, {falls} falls)")
