"""Tipping states of the ant: where its righting policy starts (``train.task=right``).

Real falls come about once in 60,000 steps of the shipped walker: far too rare to fit or train
on. So the walker walks the maze arenas toward random nearby goals, as in training, overdriven
(its actions times ``overdrive``, 2 by default, clipped to the ant's range: about one tip in 1,000
steps, turning at 2.7 rad/s when up-z crosses 0.5, as the real falls do at 2.8), and optionally
kicked (every step a ``kick`` chance of a sudden spin of ``spin`` rad/s about a random horizontal
axis of the body: 4.1 rad/s at 0.5, harder than real falls). Where it tips, the body's MuJoCo state
is kept the first time its up axis's z drops below each of ``below`` (0.5, 0.25, 0); the body then
starts afresh. The 8 real falls of the Medium / Large bench are held out: they measure the
recovery (``benchmarks/righting_probe.py``, docs/lowlevel.md).

    python -m ink.lowlevel.tipping --out logs/train/tips_medium.npz --tips 350 --layouts gr_medium --seed 1
    python -m ink.lowlevel.tipping --out logs/train/tips_large.npz --tips 350 --layouts gr_large --seed 2
    python -m ink.lowlevel.tipping --merge logs/train/tips_medium.npz logs/train/tips_large.npz --out logs/train/tips.npz

The file holds plain arrays (``qpos``, ``qvel``, ``layout``: the index into ``layouts``,
``up``: the threshold crossed, ``layouts``), read back with ``allow_pickle=False``.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np

LAYOUTS = ("gr_medium", "gr_large")


@dataclass(frozen=True)
class Tips:
    """The tipping states: MuJoCo ``qpos`` / ``qvel`` rows, the arena layout of each, the up-z crossed."""

    qpos: np.ndarray
    qvel: np.ndarray
    layout: np.ndarray
    up: np.ndarray
    layouts: tuple[str, ...]

    def save(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez(path, qpos=self.qpos, qvel=self.qvel, layout=self.layout, up=self.up, layouts=np.array(self.layouts))

    @classmethod
    def load(cls, path: str | Path) -> "Tips":
        try:
            with np.load(path, allow_pickle=False) as z:
                return cls(z["qpos"], z["qvel"], z["layout"], z["up"], tuple(str(s) for s in z["layouts"]))
        except (OSError, KeyError, ValueError) as exc:
            raise ValueError(f"{path} is not a tipping-states file (write one with `python -m ink.lowlevel.tipping "
                             f"--out {path}`): {type(exc).__name__}") from None

    def __len__(self) -> int:
        return len(self.qpos)

    @classmethod
    def merge(cls, parts: list["Tips"]) -> "Tips":
        """One file of several (collected in parallel, e.g. one layout each): the layouts united."""
        layouts = tuple(dict.fromkeys(name for p in parts for name in p.layouts))
        index = [np.array([layouts.index(p.layouts[i]) for i in p.layout], dtype=np.int64) for p in parts]
        return cls(np.concatenate([p.qpos for p in parts]), np.concatenate([p.qvel for p in parts]),
                   np.concatenate(index), np.concatenate([p.up for p in parts]), layouts)


def place(env, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
    """Put the ant of a MuJoCo maze env in a saved state (qpos, qvel); its observation, after one
    step of no torque (as the monitor sees a body: through a step)."""
    import mujoco

    env.data.qpos[:] = qpos
    env.data.qvel[:] = qvel
    mujoco.mj_forward(env.model, env.data)
    return env.step(np.zeros(env.action_space.shape, dtype=np.float32))[0]


def collect(tips: int, seed: int = 0, layouts: tuple[str, ...] = LAYOUTS, below: tuple[float, ...] = (0.5, 0.25, 0.0),
            kick: float = 0.0, spin: tuple[float, float] = (10.0, 25.0), overdrive: float = 2.0,
            checkpoint: str = "antmaze", progress: bool = True) -> Tips:
    """``tips`` tipping episodes (spread over ``layouts``), each giving up to ``len(below)`` states:
    the walker overdriven (its actions times ``overdrive``, clipped to the ant's range) and/or kicked."""
    from tqdm import tqdm

    from ink.config import TrainConfig
    from ink.lowlevel.arenas import ReachArena
    from ink.lowlevel.policy import PolicyController

    rng = np.random.default_rng(seed)
    rows: list[tuple[np.ndarray, np.ndarray, int, float]] = []
    bar = tqdm(total=tips, desc="tipping states", unit="tip", disable=not progress)
    for li, name in enumerate(layouts):
        cfg = TrainConfig(env="antmaze", arena_layouts=(name,), min_goal=0.2, max_goal_start=1.0, max_goal_end=1.0,
                          obs_frame="heading", seed=seed + li)
        arena = PolicyArena(ReachArena(cfg), PolicyController(checkpoint, carrot=0.6, stochastic=True, seed=seed + li))
        for _ in range(tips // len(layouts) + (li < tips % len(layouts))):
            rows += arena.tip(rng, below, kick, spin, li, overdrive)
            bar.update(1)
    bar.close()
    return Tips(np.array([r[0] for r in rows]), np.array([r[1] for r in rows]),
                np.array([r[2] for r in rows], dtype=np.int64), np.array([r[3] for r in rows]), tuple(layouts))


class PolicyArena:
    """The walker walking a :class:`ink.lowlevel.arenas.ReachArena`, overdriven or kicked until it tips."""

    def __init__(self, arena, walker) -> None:
        self.arena, self.walker = arena, walker
        arena.reset(seed=int(arena.cfg.seed))

    def tip(self, rng: np.random.Generator, below: tuple[float, ...], kick: float, spin: tuple[float, float],
            layout: int, overdrive: float = 1.0) -> list[tuple[np.ndarray, np.ndarray, int, float]]:
        """Walk (overdriven, kicked) until the up-z drops below ``below[0]``; the states at each threshold
        crossed in the next 60 steps (the walker still acting, as it would); then a fresh body."""
        ar, env = self.arena, self.arena.env
        kept: list[tuple[np.ndarray, np.ndarray, int, float]] = []
        tipped_at = None
        for t in range(100_000):
            if tipped_at is None and rng.random() < kick:
                axis = rng.normal(size=2)
                env.data.qvel[3:5] += rng.uniform(*spin) * axis / np.linalg.norm(axis)
            ar.raw = env.step(np.clip(overdrive * self.walker.act(ar.raw, ar.goal), -1.0, 1.0))[0]
            ar.t += 1
            if np.linalg.norm(ar.goal - ar.raw[:2]) <= ar.cfg.goal_radius * ar.scale or ar.t >= 300:
                ar.goal, ar.t = ar._draw_goal(), 0
            up = env.up_z(ar.raw)
            for b in below[len(kept):]:
                if up < b:
                    kept.append((env.data.qpos.copy(), env.data.qvel.copy(), layout, b))
                    tipped_at = t if tipped_at is None else tipped_at
            if tipped_at is not None and (len(kept) == len(below) or t - tipped_at >= 60):
                break
        ar.reset()
        ar.t = 0
        return kept


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, help="the .npz to write")
    ap.add_argument("--tips", type=int, default=3000, help="tipping episodes (default 3000)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--layouts", nargs="+", default=list(LAYOUTS))
    ap.add_argument("--overdrive", type=float, default=2.0, help="the walker's actions times this (default 2)")
    ap.add_argument("--kick", type=float, default=0.0, help="chance a step of a sudden spin (default 0: none)")
    ap.add_argument("--merge", nargs="+", metavar="NPZ", help="instead: merge these tipping-state files into --out")
    args = ap.parse_args()
    if args.merge:
        merged = Tips.merge([Tips.load(p) for p in args.merge])
        merged.save(Path(args.out))
        print(f"{args.out}: {len(merged)} states")
        return
    if args.tips < 1 or args.overdrive <= 0 or not 0 <= args.kick < 1:
        ap.error("need --tips >= 1, --overdrive > 0 and 0 <= --kick < 1")
    tips = collect(args.tips, args.seed, tuple(args.layouts), kick=args.kick, overdrive=args.overdrive)
    tips.save(Path(args.out))
    counts = {b: int(np.sum(tips.up == b)) for b in sorted(set(tips.up.tolist()), reverse=True)}
    print(f"{len(tips)} states from {args.tips} tips -> {args.out}; per up-z threshold: {counts}")


if __name__ == "__main__":
    main()
