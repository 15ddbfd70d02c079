"""Pretraining the goal-conditioned low level (SAC, PPO for the ant) in the arenas of
:mod:`ink.lowlevel.arenas`, with a curriculum: resumable state, snapshots, the maze evaluation's
choice of snapshot, the weights-only result and its curve."""

from __future__ import annotations

import json
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ink.config import TrainConfig
from ink.lowlevel.arenas import arena, righting_rate, success_rate


def final_distances(reach: float) -> list[float]:
    """The goal distances (cells) of the final evaluation: 0.5, 1 and 1.5, then every whole cell
    and the trained reach itself, none past the reach (the distance the curriculum ended at)."""
    whole = [float(d) for d in range(2, int(np.floor(reach)) + 1)]
    return sorted({d for d in (0.5, 1.0, 1.5, *whole, float(reach)) if d <= reach})


RESUMABLE_CHANGES = ("total_steps", "eval_every", "eval_episodes", "checkpoint_every", "maze_eval_seeds")


def check_resumable(config_file: Path, cfg: TrainConfig, out_dir: Path) -> None:
    """Refuse (a :class:`ConfigError`) to resume a training whose settings differ from the ones its
    state was trained with, naming the keys: the weights would be one model, the metadata another."""
    from ink.config import ConfigError

    if not config_file.is_file():
        return  # a state saved before the settings were kept beside it
    was, now = json.loads(config_file.read_text()), json.loads(json.dumps(asdict(cfg)))
    # (a setting this InK no longer has is not compared: it was one of the removed no-op experiments)
    # (and one added since is assumed at its default, which is what the older training ran with)
    differ = [k for k in sorted(now) if k in was and k not in RESUMABLE_CHANGES and was[k] != now[k]]
    if differ:
        shown = ", ".join(f"train.{k}: {was.get(k)!r} -> {now.get(k)!r}" for k in differ[:4])
        more = f" and {len(differ) - 4} more" if len(differ) > 4 else ""
        raise ConfigError(f"{out_dir} holds a training with other settings ({shown}{more}); resume it with "
                          "the same settings, start afresh with resume=false, or give it another name=NAME")


def train(cfg: TrainConfig, out_dir: Path, checkpoint_path: Path, resume: bool = True,
          maze_evaluation: Callable[[Path, int], dict[str, Any]] | None = None) -> dict[str, Any]:
    """Train SAC; periodic SB3 checkpoints in ``out_dir`` make it resumable; the final actor is
    written as a weights-only checkpoint to ``checkpoint_path`` with its metadata and curve.
    ``maze_evaluation(snapshot, seeds)`` scores each snapshot in the maze when
    ``train.maze_eval_seeds`` is set (``python -m ink.train`` gives the AntMaze bench's).

    Long, as CleanRL's scripts are: one training reads top to bottom (arenas, model, resume,
    callback, final save); splitting it would hand the SB3 model and its callback state around."""
    import torch
    from stable_baselines3 import SAC
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm import tqdm

    torch.set_num_threads(1)
    out_dir.mkdir(parents=True, exist_ok=True)
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    n_envs = cfg.n_envs if cfg.algo == "ppo" else 1
    vec = DummyVecEnv([lambda i=i: arena(TrainConfig(**{**asdict(cfg), "seed": cfg.seed + i}))
                       for i in range(n_envs)])
    arenas = list(vec.envs)
    norm = VecNormalize(vec, gamma=cfg.gamma) if cfg.normalize else None
    env: Any = norm if norm is not None else vec
    algo = {"sac": SAC, "ppo": PPO}[cfg.algo]
    resume_file = out_dir / f"{cfg.algo}_resume.zip"
    norm_file = out_dir / f"{cfg.algo}_normalize.npz"
    curve: list[tuple[int, float]] = []
    curve_file = out_dir / "curve.json"
    maze: list[dict[str, Any]] = []  # the maze evaluation of each snapshot (train.maze_eval_seeds)
    maze_file = out_dir / "maze_curve.json"
    config_file = out_dir / "train_config.json"  # the settings the resumable state was trained with
    if resume:  # whether or not this algorithm's state is there: another train.algo's training is refused too
        check_resumable(config_file, cfg, out_dir)
    if resume and resume_file.is_file():
        model = algo.load(resume_file, env=env)  # our own file from an earlier run of this command
        if curve_file.is_file():
            curve = [tuple(p) for p in json.loads(curve_file.read_text())]
        if maze_file.is_file():
            maze = json.loads(maze_file.read_text())
        if norm is not None and norm_file.is_file():
            _load_normalizer(norm, norm_file)
    elif cfg.algo == "ppo":
        model = PPO("MlpPolicy", env, learning_rate=cfg.learning_rate, n_steps=cfg.ppo_steps, batch_size=cfg.batch_size,
                    gamma=cfg.gamma, policy_kwargs={"net_arch": list(cfg.net), "log_std_init": cfg.log_std_init},
                    seed=cfg.seed, verbose=0)
        if cfg.init_from:
            _init_actor(model, norm, cfg.init_from)
    else:
        model = SAC("MlpPolicy", env, learning_rate=cfg.learning_rate, batch_size=cfg.batch_size, gamma=cfg.gamma,
                    learning_starts=cfg.learning_starts, train_freq=cfg.train_freq,
                    gradient_steps=cfg.gradient_steps, policy_kwargs={"net_arch": list(cfg.net)}, seed=cfg.seed,
                    verbose=0)
    done = int(model.num_timesteps)

    def actor(obs: np.ndarray) -> np.ndarray:
        if norm is not None:
            obs = norm.normalize_obs(obs)
        return model.predict(obs, deterministic=True)[0]

    def save_state() -> None:
        model.save(resume_file)
        config_file.write_text(json.dumps(asdict(cfg), indent=1))
        curve_file.write_text(json.dumps(curve))
        maze_file.write_text(json.dumps(maze, indent=1))
        if norm is not None:
            _save_normalizer(norm, norm_file)

    class Progress(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.bar = tqdm(total=cfg.total_steps, initial=done, desc=f"{cfg.algo.upper()} low level ({cfg.env})",
                            unit="step", mininterval=2.0)

        def _on_step(self) -> bool:
            t = self.model.num_timesteps
            frac = min(1.0, t / (cfg.curriculum_fraction * cfg.total_steps))
            for each in arenas:
                each.max_goal = cfg.max_goal_start + frac * (cfg.max_goal_end - cfg.max_goal_start)
            step = len(arenas)
            self.bar.update(step)
            if t % cfg.eval_every < step:
                sr = success_rate(actor, cfg, 1.0, cfg.eval_episodes, seed=10_000)
                curve.append((t, sr))
                self.bar.set_postfix(success_1cell=f"{sr:.2f}", max_goal=f"{arenas[0].max_goal:.2f}")
            if t % cfg.checkpoint_every < step:
                save_state()
                snapshot = out_dir / "snapshots" / f"{cfg.algo}_{t:08d}"  # weights only, for maze-level selection
                save_checkpoint(snapshot, actor_weights(model, cfg.algo, norm),
                                {"env": cfg.env, "algo": cfg.algo, "obs_scale": arenas[0].scale, "train": asdict(cfg),
                                 "steps": int(t), "curve": curve})
                if cfg.maze_eval_seeds and maze_evaluation is not None:
                    maze.append({"steps": int(t), "snapshot": str(snapshot.with_suffix(".pt")),
                                 **maze_evaluation(snapshot.with_suffix(".pt"), cfg.maze_eval_seeds)})
                    self.bar.set_postfix(maze=f"{maze[-1]['reached']}/{maze[-1]['runs']}", flips=maze[-1]["flips"])
                    maze_file.write_text(json.dumps(maze, indent=1))
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    from ink.lowlevel.policy import save_checkpoint

    t0 = time.perf_counter()
    if cfg.total_steps > done:
        model.learn(cfg.total_steps - done, callback=Progress(), reset_num_timesteps=False)
    minutes = (time.perf_counter() - t0) / 60
    save_state()
    if cfg.task == "right":  # every held-out tipping state, up to final_eval_episodes
        final = {"righted": righting_rate(actor, cfg, cfg.final_eval_episodes)}
    else:
        final = {d: success_rate(actor, cfg, d, cfg.final_eval_episodes, seed=20_000)
                 for d in final_distances(cfg.max_goal_end)}
    meta = {"env": cfg.env, "algo": cfg.algo, "obs_scale": arenas[0].scale, "train": asdict(cfg), "steps": int(model.num_timesteps),
            "minutes_this_run": round(minutes, 2), "success_at_distance_cells": final, "curve": curve}
    weights = actor_weights(model, cfg.algo, norm)
    if maze:  # ship the snapshot the maze evaluation prefers, not simply the last one
        best = best_snapshot(maze)
        import torch

        weights = torch.load(best["snapshot"], map_location="cpu", weights_only=True)
        meta.update(steps=best["steps"], selected_by=f"most goals reached in the maze evaluation at every checkpoint "
                    f"(train.maze_eval_seeds={cfg.maze_eval_seeds}): {best['reached']}/{best['runs']}, "
                    f"{best['flips']} flips", maze_curve=maze)
    save_checkpoint(checkpoint_path, weights, meta)
    for path in (out_dir / "success_curve.png", checkpoint_path.with_suffix(".png")):  # the second ships beside it
        righting = cfg.task == "right"
        plot_curve(curve, path, f"{cfg.env}: " + ("held-out tipping states righted" if righting else "success at 1 cell"),
                   maze, "held-out tipping states" if righting else "arena, goal at 1 cell")
    return meta


def best_snapshot(maze: list[dict[str, Any]]) -> dict[str, Any]:
    """The evaluated snapshot with the highest success, then the fewest flips, then the fewest mean
    samples over its reached runs (where recorded), then the latest."""
    return max(maze, key=lambda m: (m["reached"] / m["runs"], -m["flips"],
                                    -(m.get("samples_mean") or 0.0), m["steps"]))


def actor_weights(model: Any, algo: str, norm: Any = None) -> dict[str, Any]:
    """The tensors :class:`ink.lowlevel.policy.ActorNet` acts with (the actor; PPO's action log std)
    and, when trained under VecNormalize, its frozen observation statistics; SAC's twin critic rides
    along as ``critic.*`` (SoRB's distance estimate, :mod:`ink.lowlevel.critic`)."""
    import torch

    if algo == "sac":
        state = dict(model.policy.actor.state_dict())
        state.update({f"critic.{k}": v for k, v in model.policy.critic.state_dict().items()})
    else:
        state = {k: v for k, v in model.policy.state_dict().items()
                 if k.startswith(("mlp_extractor.policy_net.", "action_net.")) or k == "log_std"}
    if norm is not None:
        state.update(obs_mean=torch.as_tensor(norm.obs_rms.mean, dtype=torch.float32),
                     obs_std=torch.as_tensor(np.sqrt(norm.obs_rms.var + norm.epsilon), dtype=torch.float32),
                     obs_clip=torch.tensor(float(norm.clip_obs)))
    return state


def _init_actor(model: Any, norm: Any, checkpoint: str) -> None:
    """Warm start: PPO's actor tensors (and VecNormalize's observation statistics) from a
    weights-only checkpoint written by :func:`actor_weights`; the value network stays fresh."""
    import torch

    from ink.lowlevel.policy import checkpoint_file

    path = checkpoint_file(checkpoint)
    state = torch.load(path, map_location="cpu", weights_only=True)
    actor = {k: v for k, v in state.items() if not k.startswith("obs_")}
    missing = set(actor) - set(model.policy.state_dict())
    if missing:
        raise ValueError(f"{path} does not fit this PPO policy: unknown tensors {sorted(missing)[:3]}")
    model.policy.load_state_dict(actor, strict=False)
    if norm is not None and "obs_mean" in state:
        norm.obs_rms.mean = state["obs_mean"].double().numpy()
        norm.obs_rms.var = np.square(state["obs_std"].double().numpy()) - norm.epsilon
        norm.obs_rms.count = 1e6  # settled statistics: new data moves them slowly


def _save_normalizer(norm: Any, path: Path) -> None:
    """VecNormalize's running statistics as plain arrays (no pickle)."""
    np.savez(path, obs_mean=norm.obs_rms.mean, obs_var=norm.obs_rms.var, obs_count=norm.obs_rms.count,
             ret_mean=norm.ret_rms.mean, ret_var=norm.ret_rms.var, ret_count=norm.ret_rms.count)


def _load_normalizer(norm: Any, path: Path) -> None:
    with np.load(path, allow_pickle=False) as z:
        norm.obs_rms.mean, norm.obs_rms.var, norm.obs_rms.count = z["obs_mean"], z["obs_var"], float(z["obs_count"])
        norm.ret_rms.mean, norm.ret_rms.var, norm.ret_rms.count = z["ret_mean"], z["ret_var"], float(z["ret_count"])


def plot_curve(curve: list[tuple[int, float]], path: Path, title: str, maze: list[dict[str, Any]] = (),
               label: str = "arena, goal at 1 cell") -> None:
    """The periodic success (``label``: arena success at 1 cell, or held-out tipping states righted)
    over training and, when evaluated, maze success of each snapshot."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3))
    if curve:
        xs, ys = zip(*curve)
        ax.plot(xs, ys, marker="o", label=label)
    if maze:
        ax.plot([m["steps"] for m in maze], [m["reached"] / m["runs"] for m in maze], marker="s",
                label="AntMaze U, InK-D* (every class)")
        ax.legend(loc="lower right", fontsize=7)
    ax.set_xlabel("env steps")
    ax.set_ylabel("success rate")
    ax.set_ylim(0, 1.05)
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
