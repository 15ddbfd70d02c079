"""Pretraining the goal-conditioned SAC low level in an obstacle-free arena, with a curriculum.

Each episode starts at a random position and draws its goal at a random distance whose maximum
grows linearly over training (the paper's curriculum). Sparse reward: 1 on reaching the goal (the
episode ends), 0 otherwise. Observation: the goal relative to the agent, in maze cells. No HER:
the curriculum keeps early goals close enough for random exploration to find them.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from ink.envs.layouts import Layout
from ink.envs.pointenv import PointEnv


@dataclass
class TrainConfig:
    env: str = "pointenv"
    total_steps: int = 30_000
    seed: int = 0
    arena: int = 8  # obstacle-free arena side, in maze cells
    min_goal: float = 0.3  # goal distance range, in maze cells
    max_goal_start: float = 0.6
    max_goal_end: float = 2.5
    curriculum_fraction: float = 0.6  # of training over which the maximum grows
    goal_radius: float = 0.25  # success radius, in maze cells
    episode_steps: int = 40
    net: tuple[int, ...] = (64, 64)
    learning_rate: float = 1e-3
    batch_size: int = 256
    gamma: float = 0.95
    learning_starts: int = 1000
    eval_every: int = 2_000
    eval_episodes: int = 50
    checkpoint_every: int = 5_000
    resize: int = 2
    noise: float = 0.1


class ReachArena(gym.Env):
    """Reach a nearby goal in an empty point arena; ``max_goal`` is the curriculum's knob."""

    def __init__(self, cfg: TrainConfig) -> None:
        self.cfg = cfg
        layout = Layout("arena", np.zeros((cfg.arena, cfg.arena), dtype=bool))
        self.env = PointEnv(layout, resize=cfg.resize, noise=cfg.noise)
        self.scale = float(cfg.resize)  # world units per maze cell
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(2,), dtype=np.float32)
        self.action_space = self.env.action_space
        self.max_goal = cfg.max_goal_start
        self.t = 0

    def _obs(self) -> np.ndarray:
        return ((self.goal - self.env.pos) / self.scale).astype(np.float32)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self.env.reset(seed=seed)
        rng = self.np_random
        size = self.env.size
        margin = 0.1 * self.scale
        while True:
            pos = rng.uniform(margin, size - margin)
            d = rng.uniform(self.cfg.min_goal, max(self.max_goal, self.cfg.min_goal + 1e-3)) * self.scale
            ang = rng.uniform(0, 2 * np.pi)
            goal = pos + d * np.array([np.cos(ang), np.sin(ang)])
            if ((goal > margin) & (goal < size - margin)).all():
                break
        self.env.pos, self.goal, self.t = pos, goal, 0
        return self._obs(), {}

    def step(self, action: np.ndarray):
        self.env.step(action)
        self.t += 1
        reached = bool(np.linalg.norm(self.goal - self.env.pos) <= self.cfg.goal_radius * self.scale)
        return self._obs(), float(reached), reached, self.t >= self.cfg.episode_steps, {"is_success": reached}


def success_rate(actor: Any, cfg: TrainConfig, distance: float, episodes: int, seed: int) -> float:
    """Fraction of goals at exactly ``distance`` cells reached within an episode by ``actor(obs)``."""
    env = ReachArena(cfg)
    env.cfg = TrainConfig(**{**asdict(cfg), "min_goal": distance, "max_goal_start": distance})
    env.max_goal = distance
    wins = 0
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        for _ in range(cfg.episode_steps):
            obs, _, term, trunc, _ = env.step(actor(obs))
            if term or trunc:
                wins += int(term)
                break
    return wins / episodes


def train(cfg: TrainConfig, out_dir: Path, checkpoint_path: Path, resume: bool = True) -> dict[str, Any]:
    """Train SAC; periodic SB3 checkpoints in ``out_dir`` make it resumable; the final actor is
    written as a weights-only checkpoint to ``checkpoint_path`` with its metadata and curve."""
    import torch
    from stable_baselines3 import SAC
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm import tqdm

    torch.set_num_threads(1)
    out_dir.mkdir(parents=True, exist_ok=True)
    env = ReachArena(cfg)
    resume_file = out_dir / "sac_resume.zip"
    curve: list[tuple[int, float]] = []
    curve_file = out_dir / "curve.json"
    if resume and resume_file.is_file():
        model = SAC.load(resume_file, env=env)  # our own file from an earlier run of this command
        if curve_file.is_file():
            curve = [tuple(p) for p in json.loads(curve_file.read_text())]
    else:
        model = SAC("MlpPolicy", env, learning_rate=cfg.learning_rate, batch_size=cfg.batch_size, gamma=cfg.gamma,
                    learning_starts=cfg.learning_starts, policy_kwargs={"net_arch": list(cfg.net)}, seed=cfg.seed,
                    verbose=0)
    done = int(model.num_timesteps)

    def actor(obs: np.ndarray) -> np.ndarray:
        return model.predict(obs, deterministic=True)[0]

    class Progress(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.bar = tqdm(total=cfg.total_steps, initial=done, desc="SAC low level", unit="step")

        def _on_step(self) -> bool:
            t = self.model.num_timesteps
            frac = min(1.0, t / (cfg.curriculum_fraction * cfg.total_steps))
            env.max_goal = cfg.max_goal_start + frac * (cfg.max_goal_end - cfg.max_goal_start)
            self.bar.update(1)
            if t % cfg.eval_every == 0:
                sr = success_rate(actor, cfg, 1.0, cfg.eval_episodes, seed=10_000)
                curve.append((t, sr))
                self.bar.set_postfix(success_1cell=f"{sr:.2f}", max_goal=f"{env.max_goal:.2f}")
            if t % cfg.checkpoint_every == 0:
                self.model.save(resume_file)
                curve_file.write_text(json.dumps(curve))
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    t0 = time.perf_counter()
    if cfg.total_steps > done:
        model.learn(cfg.total_steps - done, callback=Progress(), reset_num_timesteps=False)
    minutes = (time.perf_counter() - t0) / 60
    model.save(resume_file)
    curve_file.write_text(json.dumps(curve))
    final = {d: success_rate(actor, cfg, d, 200, seed=20_000) for d in (0.5, 1.0, 1.5)}
    meta = {"env": cfg.env, "obs_scale": float(cfg.resize), "train": asdict(cfg), "steps": int(model.num_timesteps),
            "minutes_this_run": round(minutes, 2), "success_at_distance_cells": final, "curve": curve}
    from ink.lowlevel.policy import save_checkpoint

    save_checkpoint(checkpoint_path, model.policy.actor.state_dict(), meta)
    plot_curve(curve, out_dir / "success_curve.png", f"{cfg.env}: success at 1 cell")
    return meta


def plot_curve(curve: list[tuple[int, float]], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3))
    if curve:
        xs, ys = zip(*curve)
        ax.plot(xs, ys, marker="o")
    ax.set_xlabel("env steps")
    ax.set_ylabel("success rate")
    ax.set_ylim(0, 1.05)
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
