"""The goal observation shared by training and use, and the training arena's reward and falls."""

import numpy as np
import pytest

from ink.lowlevel.policy import goal_observation
from ink.config import ConfigError, TrainConfig
from ink.lowlevel.arenas import ReachArena, success_rate


def _quat_mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def _ant_raw(pos, yaw, tilt, vel):
    """A flat ant observation [x, y, z, quat, 8 joints, vx, vy, vz, 3 ang, 8 joint vel]."""
    q = _quat_mul([np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)], tilt)
    rest = np.arange(8) * 0.1
    return np.concatenate([pos, [0.6], q, rest, vel, [0.3], [0.1, -0.2, 0.05], np.arange(8) * -0.05])


def test_heading_frame_does_not_depend_on_the_ant_heading():
    tilt = np.array([np.cos(0.1), np.sin(0.1), 0.0, 0.0])  # a small roll
    pos, rel, vel = np.array([1.0, -2.0]), np.array([3.0, 1.0]), np.array([0.5, -0.25])
    ref = goal_observation(_ant_raw(pos, 0.0, tilt, vel), pos + rel, 4.0, "heading")
    assert np.allclose(ref[:2], rel / 4.0) and np.allclose(ref[3:7], tilt, atol=1e-6)
    for yaw in (0.7, -2.0, 3.0):
        c, s = np.cos(yaw), np.sin(yaw)
        rot = np.array([[c, -s], [s, c]])
        got = goal_observation(_ant_raw(pos, yaw, tilt, rot @ vel), pos + rot @ rel, 4.0, "heading")
        assert np.allclose(got, ref, atol=1e-5), yaw
        world = goal_observation(_ant_raw(pos, yaw, tilt, rot @ vel), pos + rot @ rel, 4.0, "world")
        assert not np.allclose(world, ref, atol=1e-3)


def test_goal_observation_clips_far_targets_and_rejects_unknown_frames():
    raw = np.array([0.0, 0.0, 0.5, 0.5])
    obs = goal_observation(raw, np.array([6.0, 8.0]), 2.0, reach=1.0)
    assert np.allclose(obs, [0.6, 0.8, 0.5, 0.5])
    with pytest.raises(ValueError, match="heading"):
        goal_observation(raw, np.zeros(2), 1.0, frame="body")


def test_progress_shaping_rewards_moving_toward_the_goal():
    cfg = TrainConfig(env="pointenv", arena=4, shaping=2.0, noise=0.0, seed=3)
    env = ReachArena(cfg)
    env.reset(seed=3)
    direction = (env.goal - env.raw[:2]) / np.linalg.norm(env.goal - env.raw[:2])
    _, toward, *_ = env.step(0.05 * direction)
    env.reset(seed=3)
    _, away, *_ = env.step(-0.05 * direction)
    assert toward > 0 > away
    sparse = ReachArena(TrainConfig(env="pointenv", arena=4, noise=0.0, seed=3))
    sparse.reset(seed=3)
    assert sparse.step(0.05 * direction)[1] == 0.0


def test_the_step_cost_is_paid_every_step_and_only_it_rewards_pace():
    """Progress sums to the distance however slowly it is covered; the step cost makes a slow walk cost more."""
    def walk(cost: float, speed: float) -> tuple[list[float], float]:
        env = ReachArena(TrainConfig(env="pointenv", arena=4, shaping=2.0, noise=0.0, seed=3, step_cost=cost,
                                     episode_steps=400))
        env.reset(seed=3)
        start, rewards = env._distance(), []
        for _ in range(400):
            direction = (env.goal - env.raw[:2]) / np.linalg.norm(env.goal - env.raw[:2])
            _, reward, done, _, _ = env.step(speed * direction)
            rewards.append(reward)
            if done:
                return rewards, start
        raise AssertionError("the walk never reached its goal")

    free_slow, start = walk(0.0, 0.02)
    free_fast, _ = walk(0.0, 0.08)
    paid_slow, _ = walk(0.5, 0.02)
    paid_fast, _ = walk(0.5, 0.08)
    goal_radius = TrainConfig().goal_radius
    for free in (free_slow, free_fast):  # 1 on arrival plus the distance covered, whatever the pace
        assert sum(free) - 1.0 == pytest.approx(2.0 * (start - goal_radius), abs=2.0 * 0.08)
    assert len(paid_slow) > len(paid_fast)
    assert np.allclose(np.array(paid_slow) - np.array(free_slow), -0.5)  # the same walk, 0.5 less a step
    assert sum(paid_fast) > sum(paid_slow)
    with pytest.raises(ConfigError, match="step_cost"):
        TrainConfig(step_cost=-0.1)


def test_a_chased_goal_pays_the_way_made_along_its_direction_and_turns_back_from_the_edge():
    cfg = TrainConfig(env="pointenv", arena=6, shaping=2.0, noise=0.0, seed=4, chase=1.0, max_goal_end=1.0,
                      episode_steps=300)
    env = ReachArena(cfg)
    env.reset(seed=4)
    edge_turns = 0
    for t in range(300):
        heading, pos = env.heading.copy(), env.raw[:2].copy()
        assert env._distance() == pytest.approx(1.0)  # always a cell ahead: never reached
        _, reward, terminated, truncated, info = env.step(0.3 * heading)  # straight on, 0.3 units a step
        made = float(np.dot(env.raw[:2] - pos, heading)) / env.scale
        assert made == pytest.approx(0.3 / env.scale) and reward == pytest.approx(2.0 * made)
        assert not terminated and not info["is_success"]
        if not np.allclose(env.heading, heading) and env.t % 100:  # not the 100-step redraw: the edge
            edge_turns += 1
            assert (np.minimum(env.raw[:2] - env.low, env.high - env.raw[:2]) < 1.5 * env.scale).any()
            assert np.dot((env.low + env.high) / 2 - env.raw[:2], env.heading) > 0  # turned inward
        if truncated:
            break
    assert edge_turns >= 5 and truncated and t == 299  # 12 units across at 0.3 a step: a turn every ~25 steps
    env.reset(seed=4)
    _, sideways, *_ = env.step(0.05 * np.array([-env.heading[1], env.heading[0]]))
    assert sideways == pytest.approx(0.0, abs=1e-2)  # no pay for moving across the direction
    plain = ReachArena(TrainConfig(env="pointenv", arena=6, seed=4))
    plain.reset(seed=4)
    assert plain.heading is None  # train.chase=0: every episode reaches for its goal


def test_a_fallen_ant_ends_the_episode_with_the_penalty_and_is_no_success():
    cfg = TrainConfig(env="antmaze", arena=3, fall_penalty=2.0, max_height=0.2)  # any stance is "too high"
    env = ReachArena(cfg)
    env.reset(seed=0)
    _, reward, terminated, _, info = env.step(np.zeros(8))
    assert terminated and not info["is_success"] and reward == pytest.approx(-2.0)


def test_a_wall_goal_turns_into_a_free_goal_on_contact():
    cfg = TrainConfig(env="pointenv", arena=3, arena_walls=1, wall_goals=1.0, noise=0.0, episode_steps=100, seed=2)
    env = ReachArena(cfg)
    env.reset(seed=2)
    assert env._in_wall(env.goal), "the episode aims into the wall"
    wall_goal = env.goal.copy()
    for _ in range(100):
        direction = wall_goal - env.raw[:2]
        env.step(np.clip(direction, -1, 1))
        if not env._in_wall(env.goal):
            break
    assert not env._in_wall(env.goal) and not np.allclose(env.goal, wall_goal), "contact switched the goal"


def test_renewed_goals_go_on_in_the_episode_so_a_faster_walker_earns_more():
    def walk(speed: float, renew: bool) -> tuple[float, int, bool]:
        env = ReachArena(TrainConfig(env="pointenv", arena=4, shaping=2.0, noise=0.0, seed=5, renew_goals=renew,
                                     episode_steps=200))
        env.reset(seed=5)
        total, reached = 0.0, 0
        for _ in range(200):
            goal = env.goal.copy()
            _, reward, terminated, truncated, info = env.step(speed * (goal - env.raw[:2]) / np.linalg.norm(goal - env.raw[:2]))
            total += reward
            if info["is_success"]:
                reached += 1
                assert reward > 1.0  # the goal's 1 and the last step's progress
                assert terminated != renew and (not renew or not np.allclose(env.goal, goal))  # a new goal, same episode
            if terminated or truncated:
                return total, reached, truncated
        raise AssertionError("the episode did not end")

    slow, fast = walk(0.05, True), walk(0.15, True)
    assert slow[2] and fast[2]  # both run to the time limit
    assert fast[1] > slow[1] >= 2 and fast[0] > slow[0]
    once_slow, once_fast = walk(0.05, False), walk(0.15, False)
    assert once_slow[1] == once_fast[1] == 1 and once_fast[0] == pytest.approx(once_slow[0], abs=0.4)
    toward = lambda obs: 0.1 * obs[:2] / np.linalg.norm(obs[:2])  # toward the relative goal (pointenv: the world frame)
    assert success_rate(toward, TrainConfig(env="pointenv", arena=4, noise=0.0, renew_goals=True, episode_steps=60),
                        1.0, 5, seed=0) == 1.0  # the evaluation still ends a goal's episode on reaching it


def test_goal_switch_draws_new_goals_mid_episode():
    env = ReachArena(TrainConfig(env="pointenv", arena=4, goal_switch=1.0, noise=0.0, seed=0))
    env.reset(seed=0)
    goals = set()
    for _ in range(5):
        env.step(np.zeros(2))
        goals.add(tuple(np.round(env.goal, 6)))
    assert len(goals) == 5


def test_continued_episodes_keep_the_body_and_renew_the_goal():
    env = ReachArena(TrainConfig(env="pointenv", arena=4, continue_episodes=1.0, noise=0.0, seed=0))
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.array([0.3, 0.1]))
    pos, goal = env.raw[:2].copy(), env.goal.copy()
    env.reset()
    assert np.allclose(env.raw[:2], pos) and not np.allclose(env.goal, goal) and env.t == 0
    env.reset(seed=5)  # an explicit seed always starts afresh
    assert env.t == 0 and not np.allclose(env.raw[:2], pos)






def test_the_maze_evaluation_picks_the_best_snapshot():
    from ink.lowlevel.train import best_snapshot

    curve = [{"steps": 1, "runs": 30, "reached": 24, "flips": 6}, {"steps": 2, "runs": 30, "reached": 26, "flips": 4},
             {"steps": 3, "runs": 30, "reached": 26, "flips": 3}, {"steps": 4, "runs": 30, "reached": 26, "flips": 3},
             {"steps": 5, "runs": 30, "reached": 25, "flips": 0}]
    assert best_snapshot(curve)["steps"] == 4  # most reached, then fewest flips, then the latest
    curve[2]["samples_mean"], curve[3]["samples_mean"] = 900.0, 1100.0  # recorded: the faster of the two
    assert best_snapshot(curve)["steps"] == 3


def test_the_maze_evaluation_is_the_ants_only():
    from ink.compose import compose, train_config
    from ink.config import ConfigError

    with pytest.raises(ConfigError, match="maze_eval_seeds"):
        train_config(compose(["env=pointenv", "train.maze_eval_seeds=2"], config_name="train"))


def test_turn_goals_lie_behind_the_ant():
    from ink.lowlevel.policy import heading_yaw

    env = ReachArena(TrainConfig(env="antmaze", arena=6, seed=2, turn_goals=1.0, min_goal=0.3, max_goal_start=0.6))
    env.reset(seed=2)
    yaw = heading_yaw(env.raw[3:7])
    for _ in range(20):
        to_goal = env._draw_goal() - env.raw[:2]
        ahead = float(to_goal @ np.array([np.cos(yaw), np.sin(yaw)])) / np.linalg.norm(to_goal)
        assert ahead <= -0.5 + 1e-9  # within 60 degrees of straight behind












def test_action_scale_weakens_the_ant_in_training_and_in_use_alike(tmp_path):
    import json
    import shutil

    from ink.config import ConfigError
    from ink.lowlevel.policy import CHECKPOINT_DIR, PolicyController

    a = np.array([1.0, -1.0, 0.8, -0.6, 0.4, 1.0, -1.0, 0.2])
    weak, full = ReachArena(TrainConfig(env="antmaze", arena=3, seed=1, action_scale=0.5)), \
        ReachArena(TrainConfig(env="antmaze", arena=3, seed=1))
    weak.reset(seed=1)
    full.reset(seed=1)
    for _ in range(5):
        weak.step(a)
        full.step(0.5 * a)
    assert np.allclose(weak.raw, full.raw)  # the env got half the torque
    # a checkpoint trained at a scale acts at it
    meta = json.loads((CHECKPOINT_DIR / "antmaze.json").read_text())
    for name, scale in (("strong", 1.0), ("weak", 0.5)):  # one actor, two recorded scales
        shutil.copy(CHECKPOINT_DIR / "antmaze.pt", tmp_path / f"{name}.pt")
        meta["train"]["action_scale"] = scale
        (tmp_path / f"{name}.json").write_text(json.dumps(meta))
    obs, target = weak.raw, weak.goal
    strong, scaled = PolicyController(tmp_path / "strong.pt"), PolicyController(tmp_path / "weak.pt")
    assert np.abs(strong.act(obs, target)).max() > 0.1
    assert np.allclose(scaled.act(obs, target), 0.5 * strong.act(obs, target))
    for bad in (0.0, 1.5):
        with pytest.raises(ConfigError, match="train.action_scale"):
            TrainConfig(action_scale=bad)


def test_the_training_arena_takes_the_point_envs_settings_from_its_config():
    from ink.compose import compose, train_config

    cfg = train_config(compose(["env=pointenv", "env.substeps=7", "env.noise=0.2"], config_name="train"))
    env = ReachArena(cfg).env
    assert (env.substeps, env.noise, env.resize) == (7, 0.2, 2), "env.* reaches training, no constructor default wins"
