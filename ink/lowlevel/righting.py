"""The ant's recovery from a fall: get it back on its feet and let the walker go on.

When the torso's up axis tips below ``lowlevel.right_below`` (0.8 by default: caught that early,
most falls are stopped by taking the walker's torque away), the monitor
(:class:`ink.lowlevel.continuous.MonitoredExecutor`) records a ``fell`` event and hands the body to
the recovery; when the ant stands again (up-z >= ``right_until``, torso >= 0.4 high, ``hold`` steps
in a row) it records ``righted`` and the walker goes on toward its subgoal from where the body is.
The execution fails only when the ant has not stood up after ``limit`` (``right_for``) steps.

Two recoveries, chosen by ``lowlevel.righting`` (a file in ``ink/lowlevel/checkpoints/`` or a path):

- ``NAME.json`` (the shipped ``antmaze_righting``): :class:`GaitRighting`, a scripted recovery.
  First ``settle`` steps of no torque, then a sine on every joint at full torque (:class:`Gait`),
  tried in the order its file gives; a gait that
  has not stood the ant up in ``switch_after`` steps gives way to the next. The order is chosen from
  measurement: ``python -m ink.lowlevel.righting fit`` tries every gait from every tipping state of
  :mod:`ink.lowlevel.tipping` and writes the order that rights most (docs/lowlevel.md).
- ``NAME.pt``: :class:`Righting`, a learned PPO righting policy (``python -m ink.train env=antmaze
  train.task=right``, :class:`ink.lowlevel.arenas.RightingArena`); it sees what the walker sees,
  with its own position as the target.
"""

from __future__ import annotations

import argparse
import json
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ink.config import TrainConfig

if TYPE_CHECKING:
    from ink.lowlevel.continuous import Recovery

#: the ant stands when its up axis's z is at least UPRIGHT and its torso at least STAND_HEIGHT high;
#: HOLD such steps in a row count as righted (the righting arena's success and the hand-back to the walker)
UPRIGHT, STAND_HEIGHT, HOLD = 0.8, 0.4, TrainConfig.right_hold


def stands(up_z: float, height: float, upright: float = UPRIGHT) -> bool:
    """One step of standing: the torso upright (its up axis's z at least ``upright``) and off the floor."""
    return bool(up_z >= upright and height >= STAND_HEIGHT)


@dataclass(frozen=True)
class Gait:
    """A sine on every joint at full torque: ``sin(2 pi frequency i + phase + direction j pi / 2)``
    for joint j at step i (the joints a quarter period apart, in one order or the other)."""

    frequency: float  # cycles a step
    phase: float  # radians
    direction: int  # +1 / -1

    def action(self, i: int, n: int = 8) -> np.ndarray:
        return np.sin(2 * np.pi * self.frequency * i + self.phase + self.direction * np.arange(n) * np.pi / 2)


#: the gaits tried: 2 frequencies x 4 phases x 2 joint orders
GAITS: tuple[Gait, ...] = tuple(Gait(f, q * np.pi / 2, d) for f in (0.05, 0.1) for q in range(4) for d in (1, -1))


class Upright:
    """What both recoveries share: when the body has tipped (up-z below ``below``), when it stands
    (up-z at least ``until``, never below :data:`UPRIGHT`, torso off the floor), ``hold`` and ``limit``."""

    def __init__(self, up_z: Any, below: float, limit: int, hold: int, until: float) -> None:
        """``up_z(obs)``: the env's (the z of the torso's up axis)."""
        self.up_z, self.below, self.limit, self.hold = up_z, float(below), int(limit), int(hold)
        self.until = max(float(until), UPRIGHT)

    def tipped(self, obs: np.ndarray) -> bool:
        return self.up_z(obs) < self.below

    def standing(self, obs: np.ndarray) -> bool:
        return stands(self.up_z(obs), float(obs[2]), self.until)


class GaitRighting(Upright):
    """A :class:`ink.lowlevel.continuous.Recovery`: first ``settle`` steps of no torque (the walker's
    own push stops: caught early, most tipping bodies settle back on their feet), then the gaits of
    ``order`` one after another, ``switch_after`` steps each, until the ant stands (the monitor
    decides; ``limit`` ends it)."""

    def __init__(self, order: list[Gait], switch_after: int, up_z: Any, below: float, limit: int,
                 path: Path | None = None, settle: int = 0, until: float = UPRIGHT) -> None:
        if not order or switch_after < 1 or settle < 0:
            raise ValueError("a scripted righting needs at least one gait, switch_after >= 1 and settle >= 0")
        super().__init__(up_z, below, limit, HOLD, until)
        self.order, self.switch_after, self.path, self.settle = list(order), int(switch_after), path, int(settle)
        self.i = 0

    @classmethod
    def load(cls, path: Path, up_z: Any, below: float, limit: int, until: float = UPRIGHT) -> "GaitRighting":
        try:
            spec = json.loads(path.read_text())
            order = [Gait(float(g["frequency"]), float(g["phase"]), int(g["direction"])) for g in spec["order"]]
            switch_after, settle = int(spec["switch_after"]), int(spec.get("settle", 0))
            return cls(order, switch_after, up_z, below, limit, path, settle, until)
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ValueError(f"{path} is not a scripted righting (written by `python -m ink.lowlevel.righting fit`): "
                             f"{type(exc).__name__}") from None

    def start(self, obs: np.ndarray) -> None:
        self.i = 0

    def act(self, obs: np.ndarray) -> np.ndarray:
        i, self.i = self.i - self.settle, self.i + 1
        if i < 0:
            return np.zeros(8)
        return self.order[(i // self.switch_after) % len(self.order)].action(i % self.switch_after)


class Righting(Upright):
    """A :class:`ink.lowlevel.continuous.Recovery`: a learned righting policy (``train.task=right``)."""

    def __init__(self, checkpoint: str | Path, up_z: Any, below: float, limit: int, seed: int,
                 stochastic: bool = True, until: float = UPRIGHT) -> None:
        """``up_z(obs)``: the env's (the z of the torso's up axis); ``seed``: the policy's noise."""
        from ink.lowlevel.policy import PolicyController

        self.policy = PolicyController(checkpoint, stochastic=stochastic, seed=seed)
        train = self.policy.meta.get("train", {})
        if train.get("task") != "right":
            raise ValueError(f"{self.policy.path} was not trained to right the ant (train.task=right)")
        self.path = self.policy.path
        super().__init__(up_z, below, limit, int(train.get("right_hold", HOLD)), until)

    def start(self, obs: np.ndarray) -> None:
        self.policy.start(obs, np.asarray(obs[:2], dtype=np.float64))

    def act(self, obs: np.ndarray) -> np.ndarray:
        return self.policy.act(obs, np.asarray(obs[:2], dtype=np.float64))


def recovery(name: str, up_z: Any, below: float, limit: int, seed: int, until: float = UPRIGHT) -> GaitRighting | Righting:
    """``lowlevel.righting``'s recovery: a scripted one (``.json``) or a learned one (``.pt``); a bare
    name is looked up in ``ink/lowlevel/checkpoints/`` (``NAME.pt`` where there is one: a policy's
    ``.json`` beside it is its metadata; else ``NAME.json``)."""
    from ink.lowlevel.policy import CHECKPOINT_DIR

    path = Path(name)
    if not path.suffix:
        path = CHECKPOINT_DIR / f"{name}.pt"
        if not path.is_file():
            path = path.with_suffix(".json")
    if path.suffix == ".json":
        if not path.is_file():
            raise FileNotFoundError(f"no scripted righting at {path}: write one with `python -m ink.lowlevel.righting fit`")
        return GaitRighting.load(path, up_z, below, limit, until)
    return Righting(path, up_z, below, limit, seed, until=until)


# -- choosing the gaits from measurement (python -m ink.lowlevel.righting fit) ----------------------


def fit(tips_path: str, out: Path, steps: int, switch_after: int, progress: bool = True, jobs: int = 1,
        settle: int = 0) -> dict[str, Any]:
    """Try every gait of :data:`GAITS` from every tipping state at the hand-over (up-z 0.5) of the
    training nine in ten (:class:`ink.lowlevel.arenas.RightingArena`'s split); order the gaits
    greedily (each next gait the one that rights most of the states the ones before it left
    standing down within ``switch_after`` steps: an upper bound, since a gait that failed leaves the
    body elsewhere); report the order's success on the held-out tenth by running it as the monitor does."""
    from tqdm import tqdm

    from ink.envs.mujoco import AntMaze
    from ink.lowlevel.tipping import Tips

    tips = Tips.load(tips_path)
    envs = ant_envs(tips.layouts)
    index = np.arange(len(tips))
    at_hand_over = index[tips.up == tips.up.max()]
    train, held = at_hand_over[at_hand_over % 10 != 0], at_hand_over[at_hand_over % 10 == 0]
    within = np.zeros((len(train), len(GAITS)), dtype=bool)
    with ProcessPoolExecutor(jobs) as pool, tqdm(total=len(GAITS), desc="gaits tried from every state", unit="gait",
                                                  disable=not progress) as bar:
        futures = {pool.submit(gait_column, tips_path, train, g, switch_after): g for g in range(len(GAITS))}
        for done in as_completed(futures):
            within[:, futures[done]] = done.result()
            bar.update(1)
    order, left = [], np.ones(len(train), dtype=bool)
    while left.any() and len(order) < len(GAITS):
        g = int(np.argmax(within[left].sum(0)))
        if not within[left, g].any():
            break
        order.append(g)
        left &= ~within[:, g]
    if not order:
        raise ValueError(f"no gait stood the ant up within {switch_after} steps from any of the {len(train)} tipping "
                         f"states of {tips_path}: collect more (python -m ink.lowlevel.tipping) or raise --switch-after")
    righting = GaitRighting([GAITS[g] for g in order], switch_after, AntMaze.up_z, 0.5, steps, settle=settle)
    held_out = [steps_to_stand(envs[int(tips.layout[k])], tips.qpos[k], tips.qvel[k], righting) for k in held]
    spec = {"kind": "gait_righting", "settle": settle, "switch_after": switch_after, "limit_measured": steps,
            "order": [asdict(GAITS[g]) for g in order],
            "measured": {"tips": tips_path, "train_states": int(len(train)), "held_out_states": int(len(held)),
                         "each_gait_within_switch_after": [round(float(v), 4) for v in within.mean(0)],
                         "any_gait_within_switch_after": round(float(within.any(1).mean()), 4),
                         "held_out_righted": round(float(np.mean([h is not None for h in held_out])), 4),
                         "held_out_median_steps": float(np.median([h for h in held_out if h is not None]))
                         if any(h is not None for h in held_out) else None}}
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(spec, indent=1))
    return spec


def ant_envs(layouts: tuple[str, ...]) -> list[Any]:
    from ink.envs.layouts import load_layout
    from ink.envs.mujoco import AntMaze

    envs = [AntMaze(load_layout(name)) for name in layouts]
    for env in envs:
        env.reset(seed=0)
    return envs


def gait_column(tips_path: str, states: np.ndarray, g: int, steps: int) -> np.ndarray:
    """Whether gait ``g`` stands the ant up within ``steps`` from each of ``states`` (one worker's share)."""
    from ink.lowlevel.tipping import Tips

    from ink.envs.mujoco import AntMaze

    tips = Tips.load(tips_path)
    envs = ant_envs(tips.layouts)
    alone = GaitRighting([GAITS[g]], steps, AntMaze.up_z, 0.5, steps)  # the one gait, for ``steps``
    return np.array([steps_to_stand(envs[int(tips.layout[k])], tips.qpos[k], tips.qvel[k], alone) is not None
                     for k in states])


def steps_to_stand(env: Any, qpos: np.ndarray, qvel: np.ndarray, righting: Recovery) -> int | None:
    """Steps until ``righting`` (a recovery) stands the ant up from the tipping state (qpos, qvel),
    acting as under the monitor; None when ``righting.limit`` steps pass first."""
    from ink.lowlevel.tipping import place

    obs = place(env, qpos, qvel)
    righting.start(obs)
    held = 0
    for i in range(righting.limit):
        obs = env.step(righting.act(obs).astype(np.float32))[0]
        held = held + 1 if righting.standing(obs) else 0
        if held >= righting.hold:
            return i + 1
    return None


def main() -> None:
    ap = argparse.ArgumentParser(prog="python -m ink.lowlevel.righting", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    f = sub.add_parser("fit", help="choose the scripted righting's gaits from tipping states")
    f.add_argument("--tips", required=True, help="tipping states (python -m ink.lowlevel.tipping)")
    f.add_argument("--out", required=True, help="the .json to write (ink/lowlevel/checkpoints/antmaze_righting.json ships)")
    f.add_argument("--switch-after", type=int, default=100, help="steps a gait is given before the next (default 100)")
    f.add_argument("--limit", type=int, default=400, help="steps of righting in the held-out measurement (default 400)")
    f.add_argument("--settle", type=int, default=40, help="steps of no torque before the gaits (default 40)")
    f.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="processes (default: one per core)")
    args = ap.parse_args()
    if args.switch_after < 1 or args.limit < args.switch_after or args.settle < 0:
        ap.error("need --switch-after >= 1, --limit >= --switch-after and --settle >= 0")
    try:
        spec = fit(args.tips, Path(args.out), args.limit, args.switch_after, jobs=max(1, args.jobs), settle=args.settle)
    except ValueError as exc:
        raise SystemExit(f"error: {exc}") from None
    m = spec["measured"]
    print(f"order: {len(spec['order'])} gaits; any gait within {args.switch_after} steps: "
          f"{m['any_gait_within_switch_after']:.2f} of {m['train_states']} states; held out, the order: "
          f"{m['held_out_righted']:.2f} of {m['held_out_states']} righted within {args.limit} -> {args.out}")


if __name__ == "__main__":
    main()
