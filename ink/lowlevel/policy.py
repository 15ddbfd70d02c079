"""Goal-conditioned low-level policies: weights-only checkpoints and the controller that uses them.

A checkpoint is a ``.pt`` file holding only tensors (loaded with ``torch.load(weights_only=True)``,
so no pickled object is ever executed) plus a ``.json`` file with its metadata (observation
scaling, network sizes, training budget and measured success). The network is SB3 SAC's actor:
rebuilt here from the tensor shapes (:class:`ActorNet`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch
from torch import nn

CHECKPOINT_DIR = Path(__file__).resolve().parent / "checkpoints"


class ActorNet(nn.Module):
    """A trained SB3 actor rebuilt from its tensors alone.

    SAC: ``tanh(mu(latent_pi(obs)))`` with ReLU layers; PPO: ``clip(action_net(policy_net(obs)))``
    with Tanh layers (SB3's defaults). Linear layers sit at indices 0, 2, 4, ... in both. Optional
    tensors ``obs_mean``, ``obs_std`` and ``obs_clip`` normalise the input as VecNormalize did.
    """

    LAYOUTS = {"sac": ("latent_pi", "mu", nn.ReLU), "ppo": ("mlp_extractor.policy_net", "action_net", nn.Tanh)}

    def __init__(self, state: dict[str, torch.Tensor], algo: str = "sac") -> None:
        super().__init__()
        if algo not in self.LAYOUTS:
            raise ValueError(f"unknown checkpoint algorithm {algo!r}; expected one of {sorted(self.LAYOUTS)}")
        body, head, act = self.LAYOUTS[algo]
        self.algo = algo
        idx = sorted({int(k[len(body) + 1:].split(".")[0]) for k in state if k.startswith(body + ".")})
        layers: list[nn.Module] = []
        for i in idx:
            w = state[f"{body}.{i}.weight"]
            layers += [nn.Linear(w.shape[1], w.shape[0]), act()]
        self.body = nn.Sequential(*layers)
        w = state[f"{head}.weight"]
        self.head = nn.Linear(w.shape[1], w.shape[0])
        own = {f"body.{k[len(body) + 1:]}": v for k, v in state.items() if k.startswith(body + ".")}
        own.update({f"head.{k[len(head) + 1:]}": v for k, v in state.items() if k.startswith(head + ".")})
        self.load_state_dict(own)
        # observation normalisation (SB3 VecNormalize statistics, frozen), when trained with it
        n_in = self.n_in = self.body[0].in_features  # the observation size it was trained on
        self.register_buffer("obs_mean", state.get("obs_mean", torch.zeros(n_in)).float())
        self.register_buffer("obs_std", state.get("obs_std", torch.ones(n_in)).float())
        self.clip = float(state["obs_clip"]) if "obs_clip" in state else float("inf")
        # PPO's state-independent action noise, when the checkpoint carries it (for stochastic acting)
        self.register_buffer("log_std", state["log_std"].float() if "log_std" in state else torch.empty(0))

    @property
    def can_sample(self) -> bool:
        """A PPO actor saved with its log std can act stochastically, as it was trained."""
        return self.algo == "ppo" and self.log_std.numel() > 0

    def forward(self, obs: torch.Tensor, noise: torch.Tensor | None = None) -> torch.Tensor:
        """The deterministic action, or (PPO, ``noise`` ~ N(0, 1)) a sample of the trained Gaussian."""
        obs = torch.clamp((obs - self.obs_mean) / self.obs_std, -self.clip, self.clip)
        out = self.head(self.body(obs))
        if noise is not None:
            if not self.can_sample:
                raise ValueError("stochastic acting needs a PPO checkpoint saved with its log_std")
            out = out + torch.exp(self.log_std) * noise
        return torch.tanh(out) if self.algo == "sac" else torch.clamp(out, -1.0, 1.0)


def heading_yaw(quat: np.ndarray) -> float:
    """The yaw (rotation about z) of an orientation quaternion [w, x, y, z]."""
    w, x, y, z = quat
    return float(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


def goal_observation(raw: np.ndarray, target: np.ndarray, scale: float, frame: str = "world",
                     reach: float = np.inf) -> np.ndarray:
    """What a goal-conditioned policy sees, in training and in use (one definition for both).

    ``raw`` is the env's flat observation ``[x, y, *rest]``; the result is
    ``[(target - position) / scale, *rest]`` with the relative target shortened to ``reach`` cells.
    ``frame="heading"`` (the ant: ``rest = [z, qw, qx, qy, qz, 8 joints, vx, vy, vz, ...]``) turns the
    target and the planar velocity into the torso's heading frame and removes the heading from the
    orientation, so that the policy need not learn the same gait once per direction.
    """
    raw = np.asarray(raw, dtype=np.float64)
    rel = (np.asarray(target, dtype=np.float64) - raw[:2]) / scale
    norm = float(np.linalg.norm(rel))
    if norm > reach:
        rel *= reach / norm
    rest = raw[2:].copy()
    if frame == "heading":
        yaw = heading_yaw(rest[1:5])
        c, s = np.cos(yaw), np.sin(yaw)
        rot = np.array([[c, s], [-s, c]])  # world -> heading frame
        rel = rot @ rel
        rest[13:15] = rot @ rest[13:15]
        h = np.array([np.cos(yaw / 2), 0.0, 0.0, -np.sin(yaw / 2)])  # the heading's inverse rotation
        w1, x1, y1, z1 = h
        w2, x2, y2, z2 = rest[1:5]
        rest[1:5] = [w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2]
    elif frame != "world":
        raise ValueError(f"unknown observation frame {frame!r}: use 'world' or 'heading'")
    return np.concatenate([rel, rest]).astype(np.float32)


def save_checkpoint(path: Path, actor_state: dict[str, torch.Tensor], meta: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save({k: v.detach().cpu() for k, v in actor_state.items()}, path.with_suffix(".pt"))
    path.with_suffix(".json").write_text(json.dumps(meta, indent=2))


def checkpoint_file(checkpoint: str | Path) -> Path:
    """Where a checkpoint is: a name (no suffix) in ``ink/lowlevel/checkpoints/``, else the path given."""
    path = Path(checkpoint)
    return CHECKPOINT_DIR / f"{path}.pt" if not path.suffix else path


def checkpoint_path(checkpoint: str | Path) -> Path:
    """A checkpoint's ``.pt`` file: a name in ``ink/lowlevel/checkpoints/`` or a path."""
    path = checkpoint_file(checkpoint)
    if path.suffix != ".pt":
        raise FileNotFoundError(f"{path} is not a checkpoint: give a name in {CHECKPOINT_DIR} or the path of a .pt "
                                "file (with its .json beside it)")
    if not path.is_file():
        raise FileNotFoundError(f"no low-level checkpoint at {path}: train one with `python -m ink.train` "
                                "or use lowlevel=scripted for the point envs")
    return path


def read_checkpoint(path: Path) -> tuple[dict[str, torch.Tensor], dict]:
    """A checkpoint's tensors (weights only: no pickled code is run) and its ``.json`` metadata; a
    damaged, empty or foreign file is a ``ValueError`` naming it."""
    meta_path = path.with_suffix(".json")
    if not meta_path.is_file():
        raise FileNotFoundError(f"{path} has no metadata {meta_path.name} beside it (written with the weights by "
                                "`python -m ink.train`)")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
        meta = json.loads(meta_path.read_text())
    except Exception as exc:  # noqa: BLE001 - torch raises many kinds (UnpicklingError, EOFError, RuntimeError)
        raise ValueError(f"{path} is not a readable weights-only checkpoint (damaged, empty, or not written by "
                         f"torch.save: {type(exc).__name__})") from None
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise ValueError(f"{path} does not hold a dict of tensors (an actor's weights)")
    if not isinstance(meta, dict):
        raise ValueError(f"{meta_path} is not a checkpoint's metadata (a JSON object)")
    return state, meta


def trained_reach(meta: dict) -> float:
    """Maze cells: the farthest goal a checkpoint's policy was trained on (its curriculum's last
    distance, ``train.max_goal_end`` in its metadata); unbounded when the metadata does not say."""
    return float(meta.get("train", {}).get("max_goal_end", np.inf))


def set_threads(n: int) -> None:
    """Torch's intra-op threads for this process's inference (``lowlevel.threads``). Torch's
    default, one per core, makes N concurrent runs on N cores fight over N x N threads; a policy's
    forward pass is a few small matrix products, no faster on more than one."""
    if torch.get_num_threads() != n:
        torch.set_num_threads(n)


class PolicyController:
    """Acts with a trained goal-conditioned actor on :func:`goal_observation`, the relative target
    clipped to ``carrot`` cells (default: the distance the policy was trained on)."""

    def __init__(self, checkpoint: str | Path, carrot: float | None = None, stochastic: bool = False,
                 seed: int | None = None) -> None:
        path = self.path = checkpoint_path(checkpoint)
        state, self.meta = read_checkpoint(path)
        try:
            self.net = ActorNet(state, self.meta.get("algo", "sac")).eval()
        except (KeyError, IndexError, AttributeError) as exc:
            raise ValueError(f"{path} does not hold an actor's weights ({type(exc).__name__}: {exc})") from None
        self.obs_scale = float(self.meta.get("obs_scale", 1.0))
        self.frame = str(self.meta.get("train", {}).get("obs_frame", "world"))
        # targets farther than the curriculum's last goal distance are out of the training
        # distribution: the policy is shown a point that far along the line instead (a carrot)
        self.reach = trained_reach(self.meta)
        self.trained_reach = self.reach  # maze cells: the farthest goal it was trained on (subgoals=line_of_sight)
        self.action_scale = float(self.meta.get("train", {}).get("action_scale", 1.0))  # as trained (train.action_scale)
        if carrot is not None:  # a closer carrot keeps the agent walking (the ant freezes near the edge of its reach)
            if not 0 < carrot <= self.reach:
                raise ValueError(f"carrot={carrot} must be in (0, {self.reach}] cells, the policy's trained reach")
            self.reach = float(carrot)
        self.name = f"{self.meta.get('algo', 'sac')}:{path.stem}"
        # acting as trained (sampling the policy's Gaussian) keeps a PPO ant out of the still
        # poses its deterministic mean can settle in
        if stochastic and not self.net.can_sample:
            raise ValueError(f"lowlevel.stochastic needs a PPO checkpoint with its log_std; {path} has none")
        self.stochastic = stochastic
        self.rng = np.random.default_rng(seed)

    def start(self, obs: np.ndarray, target: np.ndarray) -> None:
        pass

    def act(self, obs: np.ndarray, target: np.ndarray) -> np.ndarray:
        x = goal_observation(obs, target, self.obs_scale, self.frame, self.reach)
        noise = None
        if self.stochastic:
            noise = torch.from_numpy(self.rng.standard_normal(self.net.log_std.shape).astype(np.float32))
        with torch.no_grad():
            action = self.net(torch.from_numpy(x)[None], noise)[0].numpy().astype(np.float64)
        return self.action_scale * action
