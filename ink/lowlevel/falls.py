"""Record how the walking ant falls, for training its recovery (``train.task=right train.right_starts=...``).

    python -m ink.lowlevel.falls --out logs/train/falls.npz --falls 200

The shipped ant (or ``--checkpoint``) walks as it does in use (sampling its policy, a target at most
``--carrot`` cells ahead) after goals in the maze arenas it was trained in, one body for as long as it
stands; whenever its torso's up-z drops below ``--below`` the MuJoCo state (qpos, qvel) is kept, and
a new body starts. The file holds plain arrays (no pickle), written every 10 falls and on Ctrl-C.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from ink.config import TrainConfig
from ink.lowlevel.policy import PolicyController
from ink.lowlevel.arenas import ReachArena


def record_falls(checkpoint: str, falls: int, below: float, carrot: float, layouts: tuple[str, ...],
                 seed: int, progress: bool = True, out: Path | None = None,
                 every: int = 10) -> tuple[np.ndarray, np.ndarray, int]:
    """``falls`` fall states (qpos and qvel rows) and the env steps it took to see them; with
    ``out``, what is recorded so far is written there every ``every`` falls and on Ctrl-C."""
    walker = PolicyController(checkpoint, carrot=carrot, stochastic=True, seed=seed)
    arenas = [ReachArena(TrainConfig(env="antmaze", arena_layouts=layouts, seed=seed + i, min_goal=0.2,
                                     max_goal_start=1.0, max_goal_end=1.0, goal_switch=0.02, wall_goals=0.3,
                                     continue_episodes=0.95, episode_steps=300))
              for i in range(len(layouts))]
    qpos, qvel, steps = [], [], 0
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=falls, desc="falls recorded", unit="fall")
    for env in arenas:
        env.reset(seed=seed)
    i = 0
    try:
        while len(qpos) < falls:
            env = arenas[i % len(arenas)]
            i += 1
            for _ in range(300):
                env.step(walker.act(env.raw, env.goal))
                steps += 1
                if env.env.up_z(env.raw) < below:
                    qpos.append(env.env.data.qpos.copy())
                    qvel.append(env.env.data.qvel.copy())
                    if bar is not None:
                        bar.update(1)
                    if out is not None and len(qpos) % every == 0:
                        save(out, qpos, qvel, steps)
                    env.reset(seed=int(np.random.default_rng(seed + steps).integers(1 << 30)))  # a fresh body
                    break
            else:
                env.reset()  # a new goal; the same body goes on (continue_episodes)
    except KeyboardInterrupt:
        if out is None:
            raise
        print(f"interrupted: keeping the {len(qpos)} falls recorded so far")
    finally:
        if bar is not None:
            bar.close()
    if out is not None:
        save(out, qpos, qvel, steps)
    return np.array(qpos), np.array(qvel), steps


def save(out: Path, qpos: list[np.ndarray], qvel: list[np.ndarray], steps: int) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    np.savez(out, qpos=np.array(qpos), qvel=np.array(qvel), steps=steps)


def main() -> None:
    ap = argparse.ArgumentParser(prog="python -m ink.lowlevel.falls", description=__doc__.split("\n")[0])
    ap.add_argument("--checkpoint", default="antmaze", help="the walking ant (a name or a path)")
    ap.add_argument("--falls", type=int, default=200)
    ap.add_argument("--below", type=float, default=0.3, help="up-z that counts as falling (lowlevel.right_below)")
    ap.add_argument("--carrot", type=float, default=0.6)
    ap.add_argument("--layouts", nargs="+", default=["u", "four_rooms", "medium"])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    qpos, qvel, steps = record_falls(args.checkpoint, args.falls, args.below, args.carrot, tuple(args.layouts),
                                     args.seed, out=args.out)
    print(f"{len(qpos)} falls in {steps} env steps (one in {steps / max(len(qpos), 1):.0f}); wrote {args.out}")


if __name__ == "__main__":
    main()
