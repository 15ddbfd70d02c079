"""Pretraining the goal-conditioned SAC low level in an obstacle-free arena, with a curriculum.

Each episode starts at a random position and draws its goal at a random distance whose maximum
grows linearly over training (the paper's curriculum). Reward: 1 on reaching the goal (the
episode ends), 0 otherwise (sparse, the default), plus optional shaping for the ant: progress
toward the goal (``shaping``), a penalty for falling that also ends the episode (``fall_penalty``,
``min_up``, ``max_height``) and a control cost. Observation: :func:`ink.lowlevel.policy.goal_observation`.
No HER: the curriculum keeps early goals close enough for random exploration to find them.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any, Callable

import gymnasium as gym
import numpy as np

from ink.config import TrainConfig
from ink.envs.layouts import Layout, load_layout
from ink.envs.pointenv import PointEnv
from ink.lowlevel.policy import goal_observation, heading_yaw


class ReachArena(gym.Env):
    """Reach a nearby goal in an obstacle-free arena of the chosen env; ``max_goal`` is the
    curriculum's knob. Observation: ``[(goal - position) / cell size, *env extras]``."""

    def __init__(self, cfg: TrainConfig) -> None:
        self.cfg = cfg
        if cfg.arena_layouts:
            layout = load_layout(cfg.arena_layouts[cfg.seed % len(cfg.arena_layouts)])
        else:
            walls = np.zeros((cfg.arena, cfg.arena), dtype=bool)
            if cfg.arena_walls:
                rng = np.random.default_rng(cfg.seed)
                walls.reshape(-1)[rng.choice(walls.size, cfg.arena_walls, replace=False)] = True
            layout = Layout("arena", walls)
        if cfg.env == "pointenv":
            self.env: Any = PointEnv(layout, resize=cfg.resize, noise=cfg.noise)
        elif cfg.env in ("pointmaze", "antmaze"):
            from ink.envs.mujoco import MAZES

            self.env = MAZES[cfg.env](layout)
        else:
            raise ValueError(f"no training arena for env {cfg.env!r}: use pointenv, pointmaze or antmaze")
        ab = self.env.abstraction
        self.scale = float(ab.scale)
        self.low = np.array(ab.origin)
        self.high = self.low + np.array(layout.shape[::-1]) * self.scale
        sample, _ = self.env.reset(seed=cfg.seed)
        n = len(sample)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float32)
        self.action_space = self.env.action_space
        self.max_goal = cfg.max_goal_start
        self.t = 0
        self.raw = sample
        self.last_action: np.ndarray | None = None  # for smooth_cost; kept while the body goes on

    def _obs(self) -> np.ndarray:
        return goal_observation(self.raw, self.goal, self.scale, self.cfg.obs_frame, self.cfg.max_goal_end)

    def _distance(self) -> float:
        return float(np.linalg.norm(self.goal - self.raw[:2])) / self.scale

    def fell(self) -> bool:
        """The ant flipped, or (training only) tilted past ``min_up`` or jumped above ``max_height``."""
        if self.env.failed(self.raw):
            return True
        if self.cfg.env != "antmaze":
            return False
        return bool(self.env.up_z(self.raw) < self.cfg.min_up or self.raw[2] > self.cfg.max_height)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        rng = self.np_random
        if (seed is None and self.t and not self.fell() and self.cfg.continue_episodes
                and rng.random() < self.cfg.continue_episodes):
            self.goal, self.t = self._draw_goal(), 0  # the same body, a new goal
            return self._obs(), {}
        self._fresh_body(seed)
        if self.cfg.env == "pointenv":  # anywhere in the cell, not only its centre
            self.env.pos = self.raw = self.raw + rng.uniform(-0.4, 0.4, size=2) * self.scale
        self.goal, self.t = self._draw_goal(), 0
        walls = np.argwhere(self.env.layout.walls)
        if len(walls) and rng.random() < self.cfg.wall_goals:
            y, x = walls[int(rng.integers(len(walls)))]
            self.goal = self.env.abstraction.center((int(x), int(y)))
        return self._obs(), {}

    def _fresh_body(self, seed: int | None) -> None:
        """A new body in a random free cell (the env's own reset noise)."""
        free = self.env.layout.free_cells()
        cell = free[int(self.np_random.integers(len(free)))]
        self.raw, _ = self.env.reset(seed=None if seed is None else int(seed), options={"start": cell, "goal": cell})
        self.last_action = None

    def _action_cost(self, action: np.ndarray) -> float:
        """``ctrl_cost`` on the action's size and ``smooth_cost`` on its change since the last step."""
        cost = self.cfg.ctrl_cost * float(np.sum(np.square(action))) if self.cfg.ctrl_cost else 0.0
        if self.cfg.smooth_cost:
            last = self.last_action if self.last_action is not None else action
            cost += self.cfg.smooth_cost * float(np.sum(np.square(np.asarray(action) - last)))
        self.last_action = np.array(action, dtype=np.float64)
        return cost

    def _draw_goal(self, free: bool = False) -> np.ndarray:
        """A free point at the curriculum's distance from the agent, inside the arena; or (``cell_goals``)
        the centre of a neighbour of its cell, as the InK loop's subgoals (``free``: not a wall cell)."""
        rng, pos = self.np_random, self.raw[:2]
        if self.cfg.cell_goals and rng.random() < self.cfg.cell_goals:
            cells = self._neighbours(free)
            if cells:
                return self.env.abstraction.center(cells[int(rng.integers(len(cells)))])
        margin = 0.15 * self.scale
        # the ant: sometimes a goal behind it (within 60 degrees of its back), so that it turns round
        behind = self.cfg.env == "antmaze" and self.cfg.turn_goals and rng.random() < self.cfg.turn_goals
        for _ in range(100):
            d = rng.uniform(self.cfg.min_goal, max(self.max_goal, self.cfg.min_goal + 1e-3)) * self.scale
            ang = heading_yaw(self.raw[3:7]) + np.pi + rng.uniform(-np.pi / 3, np.pi / 3) if behind else rng.uniform(0, 2 * np.pi)
            goal = pos + d * np.array([np.cos(ang), np.sin(ang)])
            if ((goal > self.low + margin) & (goal < self.high - margin)).all() and self._in_sight(goal):
                break
        return goal

    def _neighbours(self, free: bool) -> list[tuple[int, int]]:
        """The 4-neighbours (x, y) of the agent's cell inside the arena, wall cells too unless ``free``."""
        x, y = self._layout_cell(self.raw[:2])
        h, w = self.env.layout.walls.shape
        return [(x + dx, y + dy) for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1))
                if 0 <= x + dx < w and 0 <= y + dy < h and not (free and self.env.layout.walls[y + dy, x + dx])]

    def _in_sight(self, goal: np.ndarray) -> bool:
        """No wall cell on the straight line from the agent to ``goal`` (the goal included)."""
        pos = self.raw[:2]
        return not any(self._in_wall(pos + f * (goal - pos)) for f in np.linspace(0.0, 1.0, 17)[1:])

    def _layout_cell(self, point: np.ndarray) -> tuple[int, int]:
        """The layout cell (x, y) a point lies in, unclamped (outside the arena: out of range)."""
        gx, gy = ((point - self.low) // self.scale).astype(int)
        return int(gx), int(gy)

    def _in_wall(self, point: np.ndarray) -> bool:
        gx, gy = self._layout_cell(point)
        h, w = self.env.layout.walls.shape
        return bool(0 <= gx < w and 0 <= gy < h and self.env.layout.walls[gy, gx])

    def step(self, action: np.ndarray):
        if self.cfg.goal_switch and self.np_random.random() < self.cfg.goal_switch:
            self.goal = self._draw_goal()
        before = self._distance()
        self.raw, _, _, _, info = self.env.step(self.cfg.action_scale * np.asarray(action))
        if info.get("collision") is not None and self._in_wall(self.goal):
            self.goal = self._draw_goal(free=True)  # the bump: turn to a free goal, as the InK loop would
            before = self._distance()
        self.t += 1
        after = self._distance()
        reached = after <= self.cfg.goal_radius
        fell = self.fell()
        reward = float(reached) + self.cfg.shaping * (before - after) - self.cfg.fall_penalty * fell
        reward -= self._action_cost(action)
        if self.cfg.tilt_cost and self.cfg.env == "antmaze":
            reward -= self.cfg.tilt_cost * (1.0 - self.env.up_z(self.raw))
        return (self._obs(), reward, reached or fell, self.t >= self.cfg.episode_steps,
                {"is_success": reached})


class RightingArena(ReachArena):
    """The ant starts tilted over (``right_tilt`` degrees from upright, about a random horizontal
    axis, tumbling a little) and must get back on its feet: reward for the rise of its up axis, 1 on
    standing (up-z above 0.9), the episode lost when it lies on its back (up-z below -0.9). It sees
    what the walking policy sees with the target at its own position, so one observation serves both."""

    def __init__(self, cfg: TrainConfig) -> None:
        super().__init__(cfg)
        self.falls = None
        if cfg.right_starts:
            with np.load(cfg.right_starts, allow_pickle=False) as z:
                self.falls = (z["qpos"], z["qvel"])

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        gym.Env.reset(self, seed=seed)
        import mujoco

        rng = self.np_random
        self._fresh_body(seed)
        model, data = self.env.model, self.env.data
        if self.falls is not None and rng.random() < 0.5:  # a recorded fall, moved to this cell
            k = int(rng.integers(len(self.falls[0])))
            xy = data.qpos[:2].copy()
            data.qpos[:] = self.falls[0][k]
            data.qpos[:2] = xy
            data.qvel[:] = self.falls[1][k]
        else:
            tilt = np.radians(rng.uniform(*self.cfg.right_tilt))
            axis = rng.normal(size=2)
            axis /= np.linalg.norm(axis)
            half = np.sin(tilt / 2)
            data.qpos[3:7] = [np.cos(tilt / 2), axis[0] * half, axis[1] * half, 0.0]
            data.qpos[2] = 1.3  # clear of the floor whatever the tilt: it lands as a fall does
            data.qvel[:] = 0.0
            data.qvel[3:5] = rng.normal(0.0, 0.5, size=2)  # a fall is still turning
        mujoco.mj_forward(model, data)
        self.raw = self.env.step(np.zeros(self.action_space.shape))[0]
        self.goal, self.t = self.raw[:2].copy(), 0
        return self._obs(), {}

    def step(self, action: np.ndarray):
        before = self.env.up_z(self.raw)
        self.raw, _, _, _, _ = self.env.step(self.cfg.action_scale * np.asarray(action))
        self.goal = self.raw[:2].copy()
        self.t += 1
        up = self.env.up_z(self.raw)
        righted, lost = up > 0.9, up < -0.9
        reward = float(righted) - float(lost) + 2.0 * (up - before) - self._action_cost(action)
        return self._obs(), reward, righted or lost, self.t >= self.cfg.episode_steps, {"is_success": righted}


def arena(cfg: TrainConfig) -> ReachArena:
    """The training env of ``cfg.task``."""
    return RightingArena(cfg) if cfg.task == "right" else ReachArena(cfg)


def success_rate(actor: Any, cfg: TrainConfig, distance: float, episodes: int, seed: int) -> float:
    """Fraction of goals at exactly ``distance`` cells reached within an episode by ``actor(obs)``."""
    env = arena(cfg)
    env.cfg = TrainConfig(**{**asdict(cfg), "min_goal": distance, "max_goal_start": distance,
                             "goal_switch": 0.0, "wall_goals": 0.0, "cell_goals": 0.0})  # one free goal per episode
    env.max_goal = distance
    wins = 0
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        for _ in range(cfg.episode_steps):
            obs, _, term, trunc, info = env.step(actor(obs))
            if term or trunc:
                wins += int(info["is_success"])  # a fall also terminates
                break
    return wins / episodes


#: settings that a resumed training may change: how long it runs and how it is evaluated and saved
RESUMABLE_CHANGES = ("total_steps", "eval_every", "eval_episodes", "checkpoint_every", "maze_eval_seeds")


def check_resumable(config_file: Path, cfg: TrainConfig, out_dir: Path) -> None:
    """Refuse (a :class:`ConfigError`) to resume a training whose settings differ from the ones its
    state was trained with, naming the keys: the weights would be one model, the metadata another."""
    from ink.config import ConfigError

    if not config_file.is_file():
        return  # a state saved before the settings were kept beside it
    was, now = json.loads(config_file.read_text()), json.loads(json.dumps(asdict(cfg)))
    differ = [k for k in sorted(set(was) | set(now)) if k not in RESUMABLE_CHANGES and was.get(k) != now.get(k)]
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
    if resume and resume_file.is_file():
        check_resumable(config_file, cfg, out_dir)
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
    elif cfg.init_from:
        raise ValueError("train.init_from needs train.algo=ppo (the checkpoint holds PPO's actor)")
    else:
        model = SAC("MlpPolicy", env, learning_rate=cfg.learning_rate, batch_size=cfg.batch_size, gamma=cfg.gamma,
                    learning_starts=cfg.learning_starts, train_freq=cfg.train_freq,
                    gradient_steps=cfg.gradient_steps, policy_kwargs={"net_arch": list(cfg.net)}, seed=cfg.seed,
                    verbose=0)
    done = int(model.num_timesteps)
    set_actor_trainable(model, done >= cfg.critic_warmup)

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
            for arena in arenas:
                arena.max_goal = cfg.max_goal_start + frac * (cfg.max_goal_end - cfg.max_goal_start)
            step = len(arenas)
            self.bar.update(step)
            if cfg.critic_warmup and cfg.critic_warmup <= t < cfg.critic_warmup + step:
                set_actor_trainable(self.model, True)  # the critic has had its warm-up: the actor learns again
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
    final = {d: success_rate(actor, cfg, d, cfg.final_eval_episodes, seed=20_000)
             for d in (0.5, 1.0, 1.5) if d <= cfg.max_goal_end}  # not past the distance it was trained to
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
        plot_curve(curve, path, f"{cfg.env}: success at 1 cell", maze)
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


def set_actor_trainable(model: Any, trainable: bool) -> None:
    """Freeze or free PPO's actor (its MLP, action head and log std); the value network always learns.
    Frozen tensors get no gradient, so the shared optimiser leaves them as they are."""
    if not hasattr(model.policy, "action_net"):
        return  # SAC: no warm start, nothing to freeze
    pi = model.policy
    for param in [*pi.mlp_extractor.policy_net.parameters(), *pi.action_net.parameters(), pi.log_std]:
        param.requires_grad_(trainable)


def _init_actor(model: Any, norm: Any, checkpoint: str) -> None:
    """Warm start: PPO's actor tensors (and VecNormalize's observation statistics) from a
    weights-only checkpoint written by :func:`actor_weights`; the value network stays fresh."""
    import torch

    from ink.lowlevel.policy import CHECKPOINT_DIR

    path = Path(checkpoint) if Path(checkpoint).suffix else CHECKPOINT_DIR / f"{checkpoint}.pt"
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


def plot_curve(curve: list[tuple[int, float]], path: Path, title: str, maze: list[dict[str, Any]] = ()) -> None:
    """Arena success at 1 cell over training and, when evaluated, maze success of each snapshot."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3))
    if curve:
        xs, ys = zip(*curve)
        ax.plot(xs, ys, marker="o", label="arena, goal at 1 cell")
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
