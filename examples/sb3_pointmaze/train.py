"""Train a goal-conditioned PointMaze policy with stable-baselines3 alone (no InK), the way a
researcher would elsewhere: SAC + HER on gymnasium-robotics' PointMaze_UMaze-v3 (its dict
observation: observation / achieved_goal / desired_goal, sparse reward). InK then uses the saved
model as its low level: ``python -m ink.run env=pointmaze lowlevel=sb3 lowlevel.path=MODEL.zip``.

    python examples/sb3_pointmaze/train.py --steps 40000 --out logs/sb3/pointmaze_sac_her.zip

Resumable: an existing --out is loaded and trained on (its replay buffer is saved beside it).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import gymnasium as gym
import gymnasium_robotics
import numpy as np
import torch
from stable_baselines3 import SAC, HerReplayBuffer


def success_rate(model: SAC, episodes: int, seed: int) -> float:
    env = gym.make("PointMaze_UMaze-v3")
    wins = 0
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        for _ in range(300):
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            if info.get("success") or terminated:
                wins += 1
                break
            if truncated:
                break
    return wins / episodes


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=40_000)
    ap.add_argument("--train-freq", type=int, default=4, help="env steps per gradient step (SB3's train_freq)")
    ap.add_argument("--out", default="logs/sb3/pointmaze_sac_her.zip")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--eval-episodes", type=int, default=50)
    args = ap.parse_args()
    gym.register_envs(gymnasium_robotics)
    torch.set_num_threads(1)  # small networks: one thread is as fast, and leaves the other cores alone
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    env = gym.make("PointMaze_UMaze-v3")
    buffer = out.with_suffix(".buffer.pkl")  # our own file, written by this script
    if out.is_file():
        model = SAC.load(out, env=env)
        if buffer.is_file():
            model.load_replay_buffer(buffer)
        print(f"resuming {out} at {model.num_timesteps} steps")
    else:
        model = SAC("MultiInputPolicy", env, replay_buffer_class=HerReplayBuffer,
                    replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future"},
                    learning_starts=1000, batch_size=256, gamma=0.95, learning_rate=1e-3, train_freq=args.train_freq,
                    policy_kwargs={"net_arch": [64, 64]}, seed=args.seed, verbose=0)
    t0 = time.time()
    left = args.steps - model.num_timesteps
    chunk = 10_000
    while left > 0:
        model.learn(min(chunk, left), reset_num_timesteps=False, progress_bar=False)
        left = args.steps - model.num_timesteps
        model.save(out)
        model.save_replay_buffer(buffer)
        print(f"{model.num_timesteps} steps, {time.time() - t0:.0f} s, success {success_rate(model, 20, 10_000):.2f}",
              flush=True)
    print(f"final success over {args.eval_episodes} episodes: {success_rate(model, args.eval_episodes, 20_000):.3f}")
    print(f"saved {out}")


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    main()
