"""Goal-conditioned low-level policies: weights-only checkpoints and the controller that uses them.

A checkpoint is a ``.pt`` file holding only tensors (loaded with ``torch.load(weights_only=True)``,
so no pickled object is ever executed) plus a ``.json`` file with its metadata (observation
scaling, network sizes, training budget and measured success). The network is SB3 SAC's actor:
``tanh(mu(latent_pi(obs)))``, rebuilt here from the tensor shapes.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch
from torch import nn

CHECKPOINT_DIR = Path(__file__).resolve().parent / "checkpoints"


class ActorNet(nn.Module):
    """SB3 SAC's deterministic actor rebuilt from a state dict: MLP (ReLU) -> mu -> tanh."""

    def __init__(self, state: dict[str, torch.Tensor]) -> None:
        super().__init__()
        keys = sorted({k.split(".")[1] for k in state if k.startswith("latent_pi.")}, key=int)
        layers: list[nn.Module] = []
        for i in keys:
            w = state[f"latent_pi.{i}.weight"]
            layers += [nn.Linear(w.shape[1], w.shape[0]), nn.ReLU()]
        self.latent_pi = nn.Sequential(*layers)
        w = state["mu.weight"]
        self.mu = nn.Linear(w.shape[1], w.shape[0])
        own = {k: v for k, v in state.items() if k.startswith(("latent_pi.", "mu."))}
        # our Sequential numbers Linear layers 0, 2, 4, ... exactly like SB3's
        self.load_state_dict(own)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.mu(self.latent_pi(obs)))


def save_checkpoint(path: Path, actor_state: dict[str, torch.Tensor], meta: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({k: v.detach().cpu() for k, v in actor_state.items()}, path.with_suffix(".pt"))
    path.with_suffix(".json").write_text(json.dumps(meta, indent=2))


class PolicyController:
    """Acts with a trained goal-conditioned actor: obs = (target - position) / obs_scale (+ env extras)."""

    def __init__(self, checkpoint: str | Path) -> None:
        path = Path(checkpoint)
        if not path.suffix:
            path = CHECKPOINT_DIR / f"{path}.pt"
        if not path.with_suffix(".pt").is_file():
            raise FileNotFoundError(
                f"no low-level checkpoint at {path.with_suffix('.pt')}: train one with `python -m ink.train` "
                "or use lowlevel=scripted for the point envs"
            )
        state = torch.load(path.with_suffix(".pt"), map_location="cpu", weights_only=True)
        self.meta = json.loads(path.with_suffix(".json").read_text())
        self.net = ActorNet(state).eval()
        self.obs_scale = float(self.meta.get("obs_scale", 1.0))
        self.name = f"sac:{path.stem}"

    def act(self, obs: np.ndarray, target: np.ndarray) -> np.ndarray:
        rel = (np.asarray(target, dtype=np.float64) - np.asarray(obs[:2], dtype=np.float64)) / self.obs_scale
        x = np.concatenate([rel, np.asarray(obs[2:], dtype=np.float64)]).astype(np.float32)
        with torch.no_grad():
            return self.net(torch.from_numpy(x)[None])[0].numpy().astype(np.float64)
