"""The training arena of the low level (``ReachArena``: an obstacle-free arena, or the maze arenas,
with a curriculum), and the success rate of an actor in it.

Each episode starts at a random position and draws its goal at a random distance whose maximum
grows linearly over training (the paper's curriculum). Reward: 1 on reaching the goal (the
episode ends), 0 otherwise (sparse, the default), plus optional shaping for the ant: progress
toward the goal (``shaping``), a penalty for falling that also ends the episode (``fall_penalty``,
``min_up``, ``max_height``), a control cost and a cost per step (``step_cost``: the progress
reward sums to the distance covered however slowly, so only this and the discount pay for pace).
Observation: :func:`ink.lowlevel.policy.goal_observation`.
No HER: the curriculum keeps early goals close enough for random exploration to find them.
"""

from __future__ import annotations

from dataclasses import asdict
from typing import Any

import gymnasium as gym
import numpy as np

from ink.config import TrainConfig
from ink.envs.layouts import Layout, load_layout
from ink.envs.pointenv import PointEnv
from ink.lowlevel.policy import goal_observation, heading_yaw
from ink.lowlevel.righting import stands


OGBENCH = "ogbench_"  # train.env of OGBench's bodies: ogbench_point, ogbench_ant


def is_ant(env: str) -> bool:
    """The training env's body is an ant (gymnasium-robotics' or OGBench's: the same observation layout)."""
    return env in ("antmaze", OGBENCH + "ant")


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
            self.env: Any = PointEnv(layout, resize=cfg.resize, noise=cfg.noise, substeps=cfg.substeps)
        elif cfg.env in ("pointmaze", "antmaze"):
            from ink.envs.mujoco import MAZES

            self.env = MAZES[cfg.env](layout)
        elif cfg.env.startswith(OGBENCH):  # OGBench's body in its own open arena (or its mazes: train.arena_layouts)
            from ink_ogbench.env import OGBenchMaze

            og = load_layout(cfg.arena_layouts[cfg.seed % len(cfg.arena_layouts)] if cfg.arena_layouts else "og_arena")
            self.env = OGBenchMaze(cfg.env[len(OGBENCH):], og)
            layout = og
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
        self.heading: np.ndarray | None = None  # a chased goal's direction (train.chase), else None

    def _obs(self) -> np.ndarray:
        return goal_observation(self.raw, self.goal, self.scale, self.cfg.obs_frame, self.cfg.max_goal_end)

    def _distance(self) -> float:
        return float(np.linalg.norm(self.goal - self.raw[:2])) / self.scale

    def fell(self) -> bool:
        """The ant flipped, or (training only) tilted past ``min_up`` or jumped above ``max_height``."""
        if self.env.failed(self.raw):
            return True
        if not is_ant(self.cfg.env):
            return False
        return bool(self.env.up_z(self.raw) < self.cfg.min_up or self.raw[2] > self.cfg.max_height)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        rng = self.np_random
        self.heading = None
        if (seed is None and self.t and not self.fell() and self.cfg.continue_episodes
                and rng.random() < self.cfg.continue_episodes):
            self.goal, self.t = self._draw_goal(), 0  # the same body, a new goal
            self._maybe_chase()
            return self._obs(), {}
        self._fresh_body(seed)
        if self._maybe_chase():
            return self._obs(), {}
        if self.cfg.env == "pointenv":  # anywhere in the cell, not only its centre
            self.env.pos = self.raw = self.raw + rng.uniform(-0.4, 0.4, size=2) * self.scale
        self.goal, self.t = self._draw_goal(), 0
        walls = np.argwhere(self.env.layout.walls)
        if len(walls) and rng.random() < self.cfg.wall_goals:
            y, x = walls[int(rng.integers(len(walls)))]
            self.goal = self.env.abstraction.center((int(x), int(y)))
        return self._obs(), {}

    def _maybe_chase(self) -> bool:
        """With chance ``train.chase``, this episode's goal runs ahead of the body (:meth:`_lead`)."""
        if not (self.cfg.chase and self.np_random.random() < self.cfg.chase):
            return False
        angle = self.np_random.uniform(0, 2 * np.pi)
        self.heading = np.array([np.cos(angle), np.sin(angle)])
        self.t = 0
        self._lead()
        return True

    def _lead(self) -> None:
        """A chased goal: ``max_goal_end`` cells ahead along the episode's direction, which turns toward
        the arena's middle near its edge and is drawn afresh every 100 steps (as OGBench's directional
        task for its expert, ``ogbench.online_locomotion.wrappers.GymXYWrapper``)."""
        pos, rng = self.raw[:2], self.np_random
        near_edge = ((pos < self.low + 1.5 * self.scale) | (pos > self.high - 1.5 * self.scale)).any()
        middle = (self.low + self.high) / 2 - pos
        if (self.t and self.t % 100 == 0) or (near_edge and np.dot(middle, self.heading) < 0):
            angle = (np.arctan2(middle[1], middle[0]) + rng.uniform(-np.pi / 4, np.pi / 4) if near_edge
                     else rng.uniform(0, 2 * np.pi))
            self.heading = np.array([np.cos(angle), np.sin(angle)])
        self.goal = pos + self.cfg.max_goal_end * self.scale * self.heading

    def _fresh_body(self, seed: int | None) -> None:
        """A new body in a random free cell (the env's own reset noise)."""
        free = self.env.layout.free_cells()
        cell = free[int(self.np_random.integers(len(free)))]
        self.raw, _ = self.env.reset(seed=None if seed is None else int(seed), options={"start": cell, "goal": cell})

    def _draw_goal(self) -> np.ndarray:
        """A free point at the curriculum's distance from the agent, in sight and inside the arena."""
        rng, pos = self.np_random, self.raw[:2]
        margin = 0.15 * self.scale
        # the ant: sometimes a goal behind it (within 60 degrees of its back), so that it turns round
        behind = is_ant(self.cfg.env) and self.cfg.turn_goals and rng.random() < self.cfg.turn_goals
        for _ in range(100):
            d = rng.uniform(self.cfg.min_goal, max(self.max_goal, self.cfg.min_goal + 1e-3)) * self.scale
            ang = heading_yaw(self.raw[3:7]) + np.pi + rng.uniform(-np.pi / 3, np.pi / 3) if behind else rng.uniform(0, 2 * np.pi)
            goal = pos + d * np.array([np.cos(ang), np.sin(ang)])
            if ((goal > self.low + margin) & (goal < self.high - margin)).all() and self._in_sight(goal):
                break
        return goal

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
        if self.heading is not None:
            return self._chase_step(action)
        if self.cfg.goal_switch and self.np_random.random() < self.cfg.goal_switch:
            self.goal = self._draw_goal()
        before = self._distance()
        self.raw, _, _, _, info = self.env.step(self.cfg.action_scale * np.asarray(action))
        if info.get("collision") is not None and self._in_wall(self.goal):
            self.goal = self._draw_goal()  # the bump: turn to a free goal, as the InK loop would
            before = self._distance()
        self.t += 1
        after = self._distance()
        reached = after <= self.cfg.goal_radius
        fell = self.fell()
        reward = self._reward(float(reached), before - after, fell, action)
        if reached and self.cfg.renew_goals and not fell:  # the next goal, in the same episode: pace pays
            self.goal = self._draw_goal()
            return self._obs(), reward, False, self.t >= self.cfg.episode_steps, {"is_success": True}
        return (self._obs(), reward, reached or fell, self.t >= self.cfg.episode_steps,
                {"is_success": reached})

    def _reward(self, bonus: float, progress: float, fell: bool, action: np.ndarray) -> float:
        """``bonus`` (1 on reaching), the progress reward, less the fall penalty, the step and control costs."""
        reward = bonus + self.cfg.shaping * progress - self.cfg.fall_penalty * fell - self.cfg.step_cost
        if self.cfg.ctrl_cost:
            reward -= self.cfg.ctrl_cost * float(np.sum(np.square(action)))
        return reward

    def _chase_step(self, action: np.ndarray):
        """A step of a chased goal: the progress reward is the way made along the direction (never
        reached: the episode ends by time or a fall), less the costs."""
        before = self._distance()
        self.raw = self.env.step(self.cfg.action_scale * np.asarray(action))[0]
        self.t += 1
        fell = self.fell()
        reward = self._reward(0.0, before - self._distance(), fell, action)
        self._lead()
        return self._obs(), reward, fell, self.t >= self.cfg.episode_steps, {"is_success": False}


class RightingArena(ReachArena):
    """``train.task=right``: the ant starts from a tipping state (``train.right_starts``, written by
    :mod:`ink.lowlevel.tipping`: the walker kicked over in the maze arenas) and must get back on its
    feet. Reward: twice the rise of its up axis's z each step (a potential: only the net rise counts,
    not rocking), 1 on standing for ``right_hold`` steps in a row (the episode ends), -1 on its back
    (up-z below -0.9, the episode ends), less the control cost. It sees what the walker sees, with
    its own position as the target, so the same :class:`ink.lowlevel.policy.PolicyController` acts
    with it. One tipping state in ten is held out (``held_out=True`` starts only from those)."""

    def __init__(self, cfg: TrainConfig, held_out: bool = False, tips: Any = None) -> None:
        """``tips``: ``train.right_starts`` already loaded (:class:`ink.lowlevel.tipping.Tips`), else read here."""
        from ink.lowlevel.tipping import Tips

        tips = tips if tips is not None else Tips.load(cfg.right_starts)
        layout = int(cfg.seed) % len(tips.layouts)  # env i of the vectorised training rights in layout i mod n
        super().__init__(TrainConfig(**{**asdict(cfg), "arena_layouts": (tips.layouts[layout],), "seed": layout}))
        self.cfg = cfg
        index = np.arange(len(tips))
        self.starts = index[(tips.layout == layout) & ((index % 10 == 0) == held_out)]
        if not len(self.starts):
            raise ValueError(f"{cfg.right_starts} has no {'held-out ' if held_out else ''}tipping state in "
                             f"{tips.layouts[layout]}: collect more (--tips)")
        self.tips, self.held = tips, 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        gym.Env.reset(self, seed=seed)
        from ink.lowlevel.tipping import place

        self._fresh_body(seed)
        if options and "start" in options:  # a given tipping state (the held-out evaluation)
            k = int(options["start"])
        else:
            k = int(self.starts[int(self.np_random.integers(len(self.starts)))])
        self.raw = place(self.env, self.tips.qpos[k], self.tips.qvel[k])
        self.goal, self.t, self.held = self.raw[:2].copy(), 0, 0
        return self._obs(), {}

    def step(self, action: np.ndarray):
        before = self.env.up_z(self.raw)
        self.raw = self.env.step(self.cfg.action_scale * np.asarray(action))[0]
        self.goal = self.raw[:2].copy()
        self.t += 1
        up = self.env.up_z(self.raw)
        self.held = self.held + 1 if stands(up, float(self.raw[2])) else 0
        righted, lost = self.held >= self.cfg.right_hold, up < -0.9
        reward = float(righted) - float(lost) + 2.0 * (up - before)
        if self.cfg.ctrl_cost:
            reward -= self.cfg.ctrl_cost * float(np.sum(np.square(action)))
        return self._obs(), reward, righted or lost, self.t >= self.cfg.episode_steps, {"is_success": righted}


def arena(cfg: TrainConfig) -> ReachArena:
    """The training env of ``train.task``: reaching goals, or righting the ant."""
    return RightingArena(cfg) if cfg.task == "right" else ReachArena(cfg)


def righting_rate(actor: Any, cfg: TrainConfig, episodes: int) -> float:
    """Fraction of held-out tipping states (up to ``episodes`` of them, every layout) from which
    ``actor(obs)`` stands the ant up within ``train.episode_steps``."""
    from ink.lowlevel.tipping import Tips

    tips = Tips.load(cfg.right_starts)
    envs = [RightingArena(TrainConfig(**{**asdict(cfg), "seed": i}), held_out=True, tips=tips)
            for i in range(len(tips.layouts))]
    starts = sorted((int(k), e) for e in envs for k in e.starts)[:episodes]
    wins = 0
    for k, env in starts:
        obs, _ = env.reset(seed=k, options={"start": k})
        for _ in range(cfg.episode_steps):
            obs, _, term, trunc, info = env.step(actor(obs))
            if term or trunc:
                wins += int(info["is_success"])
                break
    return wins / max(1, len(starts))


def success_rate(actor: Any, cfg: TrainConfig, distance: float, episodes: int, seed: int) -> float:
    """Fraction of goals at exactly ``distance`` cells reached within an episode by ``actor(obs)``
    (``train.task=right``: of held-out tipping states righted, whatever the distance)."""
    if cfg.task == "right":
        return righting_rate(actor, cfg, episodes)
    env = ReachArena(cfg)
    env.cfg = TrainConfig(**{**asdict(cfg), "min_goal": distance, "max_goal_start": distance,
                             "goal_switch": 0.0, "wall_goals": 0.0, "chase": 0.0, "renew_goals": False})  # one free goal per episode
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
