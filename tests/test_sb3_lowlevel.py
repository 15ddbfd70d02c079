"""A stable-baselines3 model trained elsewhere as the low level (issue #32, item 3): InK reads its
weights alone and acts exactly as SB3's own ``predict`` does (the oracle), on the env's dict
observation with the subgoal as ``desired_goal``."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def models(tmp_path_factory) -> dict[str, Path]:
    """SAC, TD3 and PPO MultiInputPolicies on PointMaze_UMaze-v3, briefly trained (the weights are
    what matters here, not their skill), saved by SB3 itself."""
    import gymnasium as gym
    import gymnasium_robotics
    from stable_baselines3 import PPO, SAC, TD3

    gym.register_envs(gymnasium_robotics)
    env = gym.make("PointMaze_UMaze-v3")
    d = tmp_path_factory.mktemp("sb3")
    out = {}
    for name, model in (("sac", SAC("MultiInputPolicy", env, learning_starts=10, policy_kwargs={"net_arch": [32, 32]})),
                        ("td3", TD3("MultiInputPolicy", env, learning_starts=10, policy_kwargs={"net_arch": [32, 16]})),
                        ("ppo", PPO("MultiInputPolicy", env, n_steps=32, batch_size=32))):
        model.learn(40)
        model.save(d / f"{name}.zip")
        out[name] = d / f"{name}.zip"
    return out


@pytest.mark.parametrize("kind", ["sac", "td3", "ppo"])
def test_the_weights_alone_act_as_sb3_predict_does(models, kind):
    import gymnasium as gym
    from stable_baselines3 import PPO, SAC, TD3

    from ink.lowlevel.sb3 import SB3Actor

    env = gym.make("PointMaze_UMaze-v3")
    model = {"sac": SAC, "td3": TD3, "ppo": PPO}[kind].load(models[kind])
    actor = SB3Actor(models[kind])
    assert actor.kind == kind
    rng = np.random.default_rng(0)
    for _ in range(200):
        obs = {"observation": rng.normal(size=4) * 2, "achieved_goal": rng.normal(size=2) * 2,
               "desired_goal": rng.normal(size=2) * 2}
        ref, _ = model.predict(obs, deterministic=True)
        assert np.allclose(actor(obs, env.action_space.low, env.action_space.high), ref, atol=1e-6)


def test_the_subgoal_is_the_desired_goal_and_the_env_its_observation(models):
    from ink.envs.layouts import load_layout
    from ink.envs.mujoco import MAZES
    from ink.lowlevel.sb3 import SB3Controller

    env = MAZES["pointmaze"](load_layout("u"))
    obs, _ = env.reset(seed=0)
    c = SB3Controller(models["sac"], env, reach=2.0)
    target = np.array([0.5, -0.25])
    seen = {}
    real = c.actor.__call__

    def spy(o, low, high):
        seen.update(o)
        return real(o, low, high)

    c.actor = type("Spy", (), {"__call__": staticmethod(spy)})()
    c.act(obs, target)
    assert np.array_equal(seen["desired_goal"], target) and np.array_equal(seen["achieved_goal"], obs[:2])
    assert np.array_equal(seen["observation"], obs[:4])  # gymnasium-robotics' PointMaze: x, y, vx, vy


def test_a_run_with_an_sb3_low_level_records_and_reproduces_and_bad_models_are_one_line(models, tmp_path):
    def run(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", *args], cwd=ROOT, capture_output=True, text=True, timeout=300)

    res = run("ink.run", "env=pointmaze", "lowlevel=sb3", f"lowlevel.path={models['sac']}", f"logs_dir={tmp_path}",
              "env.executor.budget=50")
    assert res.returncode in (0, 4, 5) and "Traceback" not in res.stderr, res.stderr
    from ink.trace import read_trace

    assert read_trace(tmp_path / "run.mcap").metadata["lowlevel"]["checkpoint"] == str(models["sac"])
    res = run("replay", "reproduce", str(tmp_path / "run.mcap"))
    assert res.returncode == 0 and "identical" in res.stdout, res.stdout + res.stderr
    (tmp_path / "junk.zip").write_bytes(b"PK not really")
    for overrides, message in ((["env=pointmaze", f"lowlevel.path={tmp_path / 'junk.zip'}"], "is not a stable-baselines3 model"),
                               (["env=antmaze", f"lowlevel.path={models['sac']}"], "acts with 2 values, the env takes 8"),
                               (["env=pointenv", f"lowlevel.path={models['sac']}"], "no goal-conditioned observation"),
                               (["env=pointmaze"], "lowlevel.path: no value given")):
        res = run("ink.run", "lowlevel=sb3", *overrides, f"logs_dir={tmp_path}")
        assert res.returncode == 2 and message in res.stderr and "Traceback" not in res.stderr, (overrides, res.stderr)
