"""A stable-baselines3 model trained elsewhere as InK's low level (``lowlevel=sb3 lowlevel.path=MODEL.zip``).

A SAC / TD3 / PPO (or A2C) ``MultiInputPolicy`` trained on gymnasium-robotics' goal-conditioned
mazes (the dict observation: ``observation`` / ``achieved_goal`` / ``desired_goal``, e.g. SAC + HER
on ``PointMaze_UMaze-v3``) drives InK's subgoals: each subgoal's centre is the ``desired_goal``.

The model's ``.zip`` is read for its weights alone (``policy.pth``, ``torch.load(weights_only=True)``);
SB3's own ``load`` would unpickle the file's other entries (spaces, schedules), which runs code
from the file. The actor is rebuilt from the weights' shapes: SB3's CombinedExtractor flattens the
dict's keys in sorted order (achieved_goal, desired_goal, observation), then the actor's MLP
(ReLU for SAC / TD3, tanh for PPO / A2C: SB3's defaults; ``lowlevel.activation`` otherwise), and
the deterministic action (SAC: tanh of the mean; TD3: its last layer's tanh; PPO: the mean, clipped),
rescaled from [-1, 1] to the env's action bounds as SB3's ``predict`` does.
"""

from __future__ import annotations

import io
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import torch

ACTIVATIONS = {"relu": torch.relu, "tanh": torch.tanh}


def _layers(state: dict[str, torch.Tensor], prefix: str) -> list[tuple[torch.Tensor, torch.Tensor]]:
    """The Linear layers ``prefix.N.weight`` / ``.bias`` of an SB3 MLP, in order."""
    idx = sorted({int(k[len(prefix):].split(".")[0]) for k in state if k.startswith(prefix) and k.endswith(".weight")})
    return [(state[f"{prefix}{i}.weight"], state[f"{prefix}{i}.bias"]) for i in idx]


#: the largest ``policy.pth`` read from a model's zip (an SB3 MLP's weights are a few MB): checked
#: from the zip's directory before any byte is inflated, and again while reading
MAX_POLICY_BYTES = 256 << 20


def read_policy(path: Path) -> dict[str, Any]:
    """The tensors of an SB3 model zip's ``policy.pth`` (nothing else in the zip is read), loaded
    with ``weights_only=True``; ``ValueError`` (one line) for a file that is not such a zip, a
    member over :data:`MAX_POLICY_BYTES`, or one holding more than tensors (a pickled object)."""
    import pickle
    import warnings

    try:
        with zipfile.ZipFile(path) as z:
            info = z.getinfo("policy.pth")
            if info.file_size > MAX_POLICY_BYTES:
                raise ValueError(f"{path}: its policy.pth inflates to {info.file_size} bytes, over the "
                                 f"{MAX_POLICY_BYTES} InK reads (ink.lowlevel.sb3.MAX_POLICY_BYTES): refused")
            with z.open(info) as f:
                data = f.read(MAX_POLICY_BYTES + 1)
            if len(data) > MAX_POLICY_BYTES:
                raise ValueError(f"{path}: its policy.pth inflates past the {MAX_POLICY_BYTES} bytes InK reads "
                                 "(its zip directory says less): refused")
        with warnings.catch_warnings():  # torch's advice on a pickle protocol: the refusal below says what matters
            warnings.simplefilter("ignore", UserWarning)
            return torch.load(io.BytesIO(data), map_location="cpu", weights_only=True)
    except pickle.UnpicklingError:
        raise ValueError(f"{path}: its policy.pth holds more than tensors (a pickled object, refused by "
                         "weights-only loading): InK reads a model's weights alone and runs nothing from the file") from None
    except (OSError, KeyError, zipfile.BadZipFile, RuntimeError, EOFError, NotImplementedError) as exc:
        raise ValueError(f"{path} is not a stable-baselines3 model .zip with a policy.pth "
                         f"({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''})") from None


class SB3Actor:
    """The deterministic actor of an SB3 model's weights (the kind read from the weights' names)."""

    def __init__(self, path: str | Path, activation: str | None = None) -> None:
        self.path = Path(path)
        state = read_policy(self.path)
        if "actor.latent_pi.0.weight" in state:
            self.kind, hidden, self.out = "sac", _layers(state, "actor.latent_pi."), (state["actor.mu.weight"], state["actor.mu.bias"])
        elif "actor.mu.0.weight" in state:
            layers = _layers(state, "actor.mu.")
            self.kind, hidden, self.out = "td3", layers[:-1], layers[-1]
        elif "mlp_extractor.policy_net.0.weight" in state:
            if "log_std" not in state:  # a Gaussian policy has its log std; a categorical one (Discrete actions) none
                raise ValueError(f"{self.path}: a discrete-action PPO / A2C policy (its weights have no log_std); "
                                 "InK's mazes take continuous actions: train it with a Box action space")
            self.kind, hidden, self.out = "ppo", _layers(state, "mlp_extractor.policy_net."), (state["action_net.weight"], state["action_net.bias"])
        else:
            raise ValueError(f"{self.path}: not the weights of an SB3 SAC, TD3 or PPO / A2C policy")
        self.hidden = hidden
        name = activation or ("tanh" if self.kind == "ppo" else "relu")
        if name not in ACTIVATIONS:
            raise ValueError(f"lowlevel.activation: use relu or tanh, got {name!r}")
        self.act_fn = ACTIVATIONS[name]
        self.n_in = int(hidden[0][0].shape[1]) if hidden else int(self.out[0].shape[1])
        self.n_out = int(self.out[0].shape[0])

    @torch.no_grad()
    def __call__(self, obs: dict[str, np.ndarray], low: np.ndarray, high: np.ndarray) -> np.ndarray:
        """The action SB3's ``predict(obs, deterministic=True)`` gives."""
        x = torch.as_tensor(np.concatenate([np.asarray(obs[k], dtype=np.float32).ravel() for k in sorted(obs)]))
        if x.shape[0] != self.n_in:
            raise ValueError(f"{self.path.name} takes {self.n_in} observation values, the env gives {x.shape[0]} "
                             f"({', '.join(f'{k}: {np.size(v)}' for k, v in sorted(obs.items()))}): train it on this env")
        for w, b in self.hidden:
            x = self.act_fn(x @ w.T + b)
        a = x @ self.out[0].T + self.out[1]
        if self.kind == "ppo":
            return np.clip(a.numpy(), low, high)
        a = torch.tanh(a)  # SAC squashes its mean; TD3's actor ends in a tanh (a module without weights)
        return low + (a.numpy() + 1.0) * 0.5 * (high - low)


class SB3Controller:
    """InK's controller protocol over an SB3 goal-conditioned model: ``desired_goal`` = the target."""

    def __init__(self, path: str | Path, env: Any, reach: float, activation: str | None = None) -> None:
        if not hasattr(env, "goal_observation"):
            raise ValueError(f"lowlevel=sb3 drives gymnasium-robotics' goal-conditioned mazes (env=pointmaze, antmaze); "
                             f"{type(env).__name__} has no goal-conditioned observation")
        self.actor = SB3Actor(path, activation)
        self.env = env
        self.low = np.asarray(env.action_space.low, dtype=np.float64)
        self.high = np.asarray(env.action_space.high, dtype=np.float64)
        if self.actor.n_out != self.low.shape[0]:
            raise ValueError(f"{self.actor.path.name} acts with {self.actor.n_out} values, the env takes "
                             f"{self.low.shape[0]}: train it on this env")
        # the observation it takes, checked now (before the run) from the env's observation's shape
        given = env.goal_observation(np.zeros(env.observation_space.shape), np.zeros(2))
        if sum(np.size(v) for v in given.values()) != self.actor.n_in:
            raise ValueError(f"{self.actor.path.name} takes {self.actor.n_in} observation values, the env gives "
                             f"{sum(np.size(v) for v in given.values())} ({', '.join(f'{k}: {np.size(v)}' for k, v in sorted(given.items()))}): "
                             "train it on this env")
        self.name = f"sb3-{self.actor.kind}:{self.actor.path.stem}"
        self.trained_reach = float(reach)
        self.path = self.actor.path

    def start(self, obs: np.ndarray, target: np.ndarray) -> None:
        pass

    def act(self, obs: np.ndarray, target: np.ndarray) -> np.ndarray:
        return self.actor(self.env.goal_observation(obs, target), self.low, self.high)


__all__ = ["SB3Actor", "SB3Controller"]
