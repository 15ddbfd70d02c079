"""Behaviour cloning of a goal-conditioned PointMaze low level from a Minari dataset that InK
exported, then that policy as InK's low level: one loop for a user of the datasets.

    # 1. data: InK runs with the shipped SAC low level, exported one episode per subgoal
    python -m ink.run -m env=pointmaze goals=5 'seed=range(20)' logs_dir=logs/bc
    python -m replay export logs/bc/multirun/DAY/TIME-PID --minari ink/pointmaze-u-sub-v0 --level subgoal
    # 2. this script: fit, save as an SB3 TD3 model, run InK with it on held-out seeds
    python examples/minari_bc/train.py ink/pointmaze-u-sub-v0 --out logs/bc/bc_td3.zip
    # 3. the same policy in any InK command
    python -m ink.run env=pointmaze lowlevel=sb3 lowlevel.path=logs/bc/bc_td3.zip

What is fitted: an SB3 ``TD3`` ``MultiInputPolicy``'s actor (gymnasium-robotics' dict observation:
``observation`` / ``achieved_goal`` / ``desired_goal``; the dataset's ``desired_goal`` is the
subgoal the low level was driving to), by mean squared error on the dataset's actions (a few
lines of torch: SB3 has no behaviour cloning of its own). Saving it as an SB3 model lets InK's
``lowlevel=sb3`` read its weights (weights only: ``policy.pth``). The report: goals reached and
samples per goal, InK-D* with the cloned low level against the shipped one, on the same seeds.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import gymnasium as gym
import gymnasium_robotics
import minari
import numpy as np
import torch
from stable_baselines3 import TD3


def steps_of(dataset_id: str) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Every (observation, action) pair of the dataset: the observation before each action, with the
    goal the action drove toward (a goal env's convention: the observation after a step holds its goal)."""
    data = minari.load_dataset(dataset_id)
    obs: dict[str, list[np.ndarray]] = {}
    actions = []
    for ep in data.iterate_episodes():
        for k, v in ep.observations.items():
            obs.setdefault(k, []).append(v[1:] if k == "desired_goal" else v[:-1])
        actions.append(ep.actions)
    return {k: np.concatenate(v).astype(np.float32) for k, v in obs.items()}, np.concatenate(actions).astype(np.float32)


def clone(obs: dict[str, np.ndarray], actions: np.ndarray, epochs: int, seed: int) -> TD3:
    """A TD3 model whose actor imitates ``actions`` (PointMaze's actions lie in [-1, 1], the actor's range)."""
    gym.register_envs(gymnasium_robotics)
    model = TD3("MultiInputPolicy", gym.make("PointMaze_UMaze-v3"), policy_kwargs={"net_arch": [256, 256]}, seed=seed)
    actor = model.actor
    opt = torch.optim.Adam(actor.parameters(), lr=1e-3)
    x = {k: torch.as_tensor(v) for k, v in obs.items()}
    y = torch.as_tensor(actions)
    gen = torch.Generator().manual_seed(seed)
    for epoch in range(epochs):
        order = torch.randperm(len(y), generator=gen)
        total = 0.0
        for i in range(0, len(y), 256):
            idx = order[i:i + 256]
            loss = torch.nn.functional.mse_loss(actor({k: v[idx] for k, v in x.items()}), y[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item() * len(idx)
        if epoch % 10 == 9 or epoch == epochs - 1:
            print(f"epoch {epoch + 1}: mean squared error {total / len(y):.4f}", flush=True)
    model.actor_target.load_state_dict(actor.state_dict())
    return model


def evaluate(lowlevel: list[str], seeds: range, goals: int) -> tuple[int, int, list[int]]:
    """InK-D* on PointMaze U with this low level: goals reached of those tried, and the samples of each reached goal."""
    from ink.build import build
    from ink.compose import compose
    from ink.record import execute

    reached = tried = 0
    samples = []
    for seed in seeds:
        results = execute(build(compose(["env=pointmaze", f"goals={goals}", f"seed={seed}", *lowlevel])), lambda m: None)
        tried += goals
        for r in results:
            if r.reached:
                reached += 1
                samples.append(r.samples)
    return reached, tried, samples


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dataset", help="a Minari dataset id from python -m replay export (PointMaze)")
    ap.add_argument("--out", default="logs/bc/bc_td3.zip")
    ap.add_argument("--epochs", type=int, default=60)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--eval-seeds", type=int, default=10, help="held-out run seeds (1000, 1001, ...) for the report")
    ap.add_argument("--eval-goals", type=int, default=5, help="goals per evaluation run")
    args = ap.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(args.seed)
    t0 = time.time()
    obs, actions = steps_of(args.dataset)
    print(f"{args.dataset}: {len(actions)} steps ({', '.join(f'{k} {v.shape[1]}' for k, v in sorted(obs.items()))})")
    model = clone(obs, actions, args.epochs, args.seed)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    model.save(out)
    print(f"saved {out} ({time.time() - t0:.0f} s)")
    seeds = range(1000, 1000 + args.eval_seeds)
    for name, lowlevel in (("cloned", ["lowlevel=sb3", f"lowlevel.path={out.resolve()}"]), ("shipped SAC", [])):
        reached, tried, samples = evaluate(lowlevel, seeds, args.eval_goals)
        mean = f"{np.mean(samples):.1f}" if samples else "-"
        print(f"InK-D* on PointMaze U, {name} low level: {reached} of {tried} goals reached "
              f"({reached / tried:.0%}), {mean} samples per reached goal", flush=True)


if __name__ == "__main__":
    main()
