import numpy as np
import pytest
import torch

from ink.envs.layouts import load_layout, shipped_layouts
from ink.lowlevel.policy import PolicyController, save_checkpoint


@pytest.mark.parametrize("kind", ["point", "ant"])
def test_mujoco_mazes_build_from_every_layout_and_step(kind):
    from ink.envs.mujoco import MAZES

    for name in shipped_layouts():
        layout = load_layout(name)
        env = MAZES[kind](layout)
        free = layout.free_cells()
        obs, info = env.reset(seed=0, options={"start": free[0], "goal": free[-1]})
        assert info["cell"] == free[0], "InK's start cell, not the env's random reset"
        for _ in range(5):
            obs, *_ = env.step(env.action_space.sample())
        assert obs.shape == env.observation_space.shape
        if kind == "ant":
            extras = env.state_extras(obs)
            assert len(extras["orientation"]) == 4 and len(extras["joints"]) == 8
        env.close()


def test_weights_only_checkpoint_matches_sb3_actor(tmp_path):
    import gymnasium as gym
    from stable_baselines3 import SAC

    env = gym.make("Pendulum-v1")
    model = SAC("MlpPolicy", env, policy_kwargs={"net_arch": [16, 16]}, seed=0, learning_starts=10)
    path = tmp_path / "p"
    save_checkpoint(path, model.policy.actor.state_dict(), {"obs_scale": 1.0, "algo": "sac"})
    ctrl = PolicyController(path.with_suffix(".pt"))
    # PolicyController feeds (target - position) then the rest; build an obs that maps to x
    rng = np.random.default_rng(0)
    for _ in range(5):
        x = rng.normal(size=3).astype(np.float32)
        expected = model.policy.actor(torch.from_numpy(x)[None], deterministic=True)[0].detach().numpy()
        obs = np.concatenate([np.zeros(2), x[2:]])
        got = ctrl.act(obs, target=x[:2])
        assert np.allclose(got, expected, atol=1e-5)
    data = torch.load(path.with_suffix(".pt"), weights_only=True)
    assert all(isinstance(v, torch.Tensor) for v in data.values())


def test_missing_checkpoint_is_a_clear_error():
    with pytest.raises(FileNotFoundError, match="python -m ink.train"):
        PolicyController("no_such_env")


def test_pointmaze_u_is_solved_with_the_shipped_policy():
    from ink.loop.agent import Agent
    from ink.envs.mujoco import MAZES
    from ink.core.grid import WALL, GridMap
    from ink.lowlevel.continuous import MonitoredExecutor
    from ink.lowlevel.policy import CHECKPOINT_DIR
    from ink.planners import make_planner

    env = MAZES["point"](load_layout("u"))
    obs, _ = env.reset(seed=0, options={"start": (0, 0), "goal": (0, 2)})
    knowledge = GridMap.unknown(env.grid_shape)
    executor = MonitoredExecutor(PolicyController(CHECKPOINT_DIR / "pointmaze.pt"), radius=0.25, stall_steps=60, budget=300, min_progress=0.02)
    agent = Agent(env, make_planner("dstar"), executor, knowledge)
    _, result = agent.run_goal(obs, (0, 2))
    assert result.reached
    assert knowledge[(0, 1)] == WALL, "the U's inner wall is learned by contact"


def test_normalised_ppo_checkpoint_matches_sb3_prediction(tmp_path):
    import gymnasium as gym
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from ink.lowlevel.train import actor_weights

    norm = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]))
    model = PPO("MlpPolicy", norm, n_steps=64, batch_size=32, policy_kwargs={"net_arch": [16, 16]}, seed=0)
    model.learn(128)  # moves the running statistics away from (0, 1)
    assert not np.allclose(norm.obs_rms.mean, 0.0)
    save_checkpoint(tmp_path / "p", actor_weights(model, "ppo", norm), {"obs_scale": 1.0, "algo": "ppo"})
    ctrl = PolicyController(tmp_path / "p.pt")
    rng = np.random.default_rng(1)
    for _ in range(5):
        x = rng.normal(size=3).astype(np.float32) * 3
        expected = model.predict(norm.normalize_obs(x), deterministic=True)[0]
        got = ctrl.act(np.concatenate([np.zeros(2), x[2:]]), target=x[:2])
        assert np.allclose(got, np.clip(expected, -1, 1), atol=1e-5)


def test_shipped_ant_walks_to_the_next_cell_in_antmaze_u():
    from ink.envs.mujoco import MAZES
    from ink.lowlevel.continuous import MonitoredExecutor

    from ink.core.grid import GridMap

    env = MAZES["ant"](load_layout("u"))
    known = GridMap.from_walls(env.layout.walls)  # the U's walls are known: brushing them is no news
    for seed in (0, 1):
        controller = PolicyController("antmaze", carrot=0.6, stochastic=True, seed=seed)
        obs, _ = env.reset(seed=seed, options={"start": (1, 0), "goal": (0, 2)})
        _, ex = MonitoredExecutor(controller, radius=0.25, stall_steps=150, budget=600, min_progress=0.02).execute(env, obs, (2, 0), known)
        assert [e.kind for e in ex.events] == ["reached"], (seed, ex.events)
    env.close()
