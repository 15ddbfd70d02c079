"""The low level's critic as a distance estimate (SoRB's edge weights, :mod:`ink.loop.sorb`).

A SAC low level trained by ``python -m ink.train`` ships its twin critic beside the actor
(``critic.qf0.*``, ``critic.qf1.*``: weights only). The reward is sparse (1 on reaching the goal,
which ends the episode) and discounted by ``gamma``, so a policy ``k`` steps from its target has
``Q(s, pi(s)) = gamma^(k - 1)``: the distance estimate is ``1 + log Q / log gamma`` steps (the
smaller of the two critics, as SAC's target uses it). Like the actor, the critic sees only the
target relative to the agent (:func:`ink.lowlevel.policy.goal_observation`), shortened to the
policy's reach: it cannot know walls, and it cannot tell apart targets beyond its reach.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch
from torch import nn

from ink.lowlevel.policy import ActorNet, goal_observation


def _mlp(state: dict[str, torch.Tensor], prefix: str) -> nn.Sequential:
    """SB3's critic MLP (Linear, ReLU, ..., Linear) from its tensors ``prefix.{0,2,4,...}.weight``."""
    idx = sorted(int(k[len(prefix) + 1:].split(".")[0]) for k in state if k.startswith(prefix + ".") and k.endswith(".weight"))
    layers: list[nn.Module] = []
    for n, i in enumerate(idx):
        w, b = state[f"{prefix}.{i}.weight"], state[f"{prefix}.{i}.bias"]
        lin = nn.Linear(w.shape[1], w.shape[0])
        lin.weight.data.copy_(w)
        lin.bias.data.copy_(b)
        layers.append(lin)
        if n < len(idx) - 1:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class Critic:
    """``distance(raw, target)``: the estimated steps from the env observation ``raw`` to the world
    position ``target`` for the checkpoint's deterministic policy."""

    def __init__(self, checkpoint: str | Path) -> None:
        from ink.lowlevel.policy import checkpoint_path

        path = checkpoint_path(checkpoint)
        state = torch.load(path, map_location="cpu", weights_only=True)
        meta = json.loads(path.with_suffix(".json").read_text())
        if meta.get("algo", "sac") != "sac" or "critic.qf0.0.weight" not in state:
            raise ValueError(f"{path} has no SAC critic: use lowlevel.checkpoint=pointenv_critic (shipped with "
                             "its critic), or retrain with python -m ink.train (SAC checkpoints now keep their critic)")
        train = meta.get("train", {})
        if str(train.get("obs_frame", "world")) != "world":
            raise ValueError(f"{path}: the critic distance needs a world-frame policy")
        self.actor = ActorNet(state, "sac").eval()
        self.qf = [_mlp(state, f"critic.qf{i}").eval() for i in range(2)]
        self.obs_scale = float(meta.get("obs_scale", 1.0))
        self.reach = float(train.get("max_goal_end", np.inf))
        self.gamma = float(train["gamma"])

    def observe(self, raw: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """The policy's observations of ``targets`` (``[n, 2]``) from one env observation ``raw``."""
        return np.stack([goal_observation(raw, t, self.obs_scale, "world", self.reach) for t in targets])

    @torch.no_grad()
    def steps(self, obs: np.ndarray) -> np.ndarray:
        """Estimated steps to the target for a batch of goal observations (``[n, d]``)."""
        x = torch.from_numpy(np.asarray(obs, dtype=np.float32))
        a = self.actor(x)
        xa = torch.cat([x, a], dim=1)
        q = torch.minimum(self.qf[0](xa), self.qf[1](xa))[:, 0].clamp(1e-6, 1.0).double().numpy()
        return 1.0 + np.log(q) / np.log(self.gamma)
