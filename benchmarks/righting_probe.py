"""Can a fallen ant get up without a learned policy? A measurement for #35 (choose a righting
policy or a scripted recovery from measurement).

The falls are real: each failed run of the Medium / Large bench (its command, from a result JSON)
is re-run with the ant's MuJoCo state (qpos, qvel) kept at every step. From the state where the
torso's up axis first dropped below each of a few thresholds (tipping: 0.5, 0.25; past lying on
its side: 0, the monitor's ``failed``), each recovery below is tried for ``--steps`` steps; it
counts as righted when the torso is upright (up-z >= 0.7, height >= 0.4) for 20 steps in a row.

    python benchmarks/righting_probe.py benchmarks/results/antmaze_gr_shipped_seed0_rerun.json \\
        benchmarks/results/antmaze_gr_shipped_seed7_rerun.json

Recoveries: ``policy`` (the ant's own policy, on toward its subgoal: what the shipped ant does),
``still`` (zero action), ``random`` (uniform actions, 4 seeds), ``push+`` / ``push-`` (every joint
at one end of its range), ``gait`` (a sine on every joint, 3 frequencies x 2 phases), ``sequence``
(the gait variants one after another, 100 steps each, for 3 x ``--steps``); with ``--righting
CHECKPOINT``, ``learned`` (that righting policy, 4 seeds of its action noise).

    python benchmarks/righting_probe.py benchmarks/results/antmaze_gr_shipped_seed{0,7}_rerun.json \\
        --righting antmaze_right --only-learned"""

from __future__ import annotations

import argparse
import json
import shlex
from pathlib import Path

import numpy as np

THRESHOLDS = (0.5, 0.25, 0.0)
UPRIGHT, HEIGHT, HOLD = 0.7, 0.4, 20


def failed_commands(paths: list[str]) -> list[list[str]]:
    out = []
    for p in paths:
        for c in json.loads(Path(p).read_text()):
            for r in c["run_details"]:
                if r["outcome"] != "reached":
                    words = shlex.split(r["command"])
                    out.append(words[3:])  # after "python -m ink.run"
    return out


def fall_states(overrides: list[str], thresholds: tuple[float, ...] = THRESHOLDS):
    """The run of ``overrides`` re-executed with the ant's state kept at every step; the env, the
    run and, per threshold, the (qpos, qvel, target) at the first step below it."""
    from ink.build import build
    from ink.compose import compose
    from ink.record import execute

    run = build(compose([*overrides, "lowlevel.righting=null"]))  # the fall as it was, with no recovery
    env = run.env
    kept: dict[float, tuple] = {}
    target = [None]
    inner_act = run.lowlevel.controller.act

    def act(obs, tgt):
        target[0] = np.asarray(tgt, dtype=np.float64)
        return inner_act(obs, tgt)

    run.lowlevel.controller.act = act
    real_step = env.step

    def step(action):
        obs, *rest = real_step(action)
        up = env.up_z(obs)
        for t in thresholds:
            if up < t and t not in kept:
                kept[t] = (env.data.qpos.copy(), env.data.qvel.copy(), target[0].copy(), obs.copy())
        return (obs, *rest)

    env.step = step
    results = execute(run, lambda m: None)
    env.step = real_step
    return run, kept, results


def restore(env, qpos, qvel) -> None:
    import mujoco

    env.data.qpos[:] = qpos
    env.data.qvel[:] = qvel
    mujoco.mj_forward(env.model, env.data)


SEQUENCE = (3, 4, 1, 0, 2, 5)  # the gait variants, most falls righted first (up-z < 0.5)
SEQUENCE_STEPS = 100


def gait(k: int, i: int, n: int) -> np.ndarray:
    """Gait variant ``k`` at step ``i``: a sine on every joint, a quarter period apart from joint to
    joint; frequency (0.05, 0.1, 0.2 cycles a step) and phase (0, a quarter period) from ``k``."""
    f = (0.05, 0.1, 0.2)[k % 3]
    phase = (0.0, np.pi / 2)[k // 3]
    return np.sin(2 * np.pi * f * i + phase + np.arange(n) * np.pi / 2)


learned: dict[int, object] = {}  # k -> the --righting policy (ink.lowlevel.righting.Righting), seeded by k


def righted(env, run, obs, target, kind: str, k: int, steps: int) -> int | None:
    """Steps until upright for HOLD steps in a row under recovery ``kind`` (variant ``k``), or None."""
    rng = np.random.default_rng(k)
    n = env.action_space.shape[0]
    held = 0
    for i in range(steps):
        if kind == "policy":
            a = run.lowlevel.controller.act(env.controller_obs(obs), target)
        elif kind == "learned":  # the recovery of --righting (a learned one's noise seeded by k)
            a = learned[k].act(env.controller_obs(obs))
        elif kind == "still":
            a = np.zeros(n)
        elif kind == "random":
            a = rng.uniform(-1, 1, n)
        elif kind == "push+":
            a = np.ones(n)
        elif kind == "push-":
            a = -np.ones(n)
        elif kind == "sequence":  # the gait variants one after another, SEQUENCE_STEPS each, until upright
            v = SEQUENCE[(i // SEQUENCE_STEPS) % len(SEQUENCE)]
            a = gait(v, i % SEQUENCE_STEPS, n)
        else:
            a = gait(k, i, n)
        obs = env.step(np.asarray(a, dtype=np.float32))[0]
        ok = env.up_z(obs) >= UPRIGHT and obs[2] >= HEIGHT
        held = held + 1 if ok else 0
        if held >= HOLD:
            return i + 1
    return None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results", nargs="+", help="bench result JSONs whose failed runs are the falls")
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--out", default=None)
    ap.add_argument("--righting", help="also this recovery (lowlevel.righting's: a scripted .json or a train.task=right "
                                       ".pt), 4 seeds; alone with --only-learned")
    ap.add_argument("--only-learned", action="store_true", help="with --righting: no scripted recovery")
    ap.add_argument("--thresholds", type=float, nargs="+", default=list(THRESHOLDS),
                    help=f"the up-z below which each recovery starts (default {' '.join(map(str, THRESHOLDS))})")
    args = ap.parse_args()
    kinds = [("policy", 0), ("still", 0), ("push+", 0), ("push-", 0)] + [("random", k) for k in range(4)] + \
            [("gait", k) for k in range(6)] + [("sequence", 0)]
    if args.only_learned:
        kinds = []
    if args.righting:
        kinds += [("learned", k) for k in range(4)]
    table: dict[tuple, list] = {}
    falls = failed_commands(args.results)
    for overrides in falls:
        run, kept, results = fall_states(overrides, tuple(args.thresholds))
        env = run.env
        if args.righting:
            from ink.lowlevel.righting import recovery

            for k in range(4):
                learned[k] = recovery(args.righting, env.up_z, 0.5, args.steps, seed=k)
        print(" ".join(overrides[2:5]), results[-1].outcome, results[-1].samples, "thresholds reached:", sorted(kept),
              flush=True)
        for t, (qpos, qvel, target, obs) in kept.items():
            for kind, k in kinds:
                restore(env, qpos, qvel)
                if kind == "policy":
                    run.lowlevel.controller.start(env.controller_obs(obs), target)
                if kind == "learned":
                    learned[k].start(env.controller_obs(obs))
                got = righted(env, run, obs, target, kind, k, args.steps * (3 if kind == "sequence" else 1))
                table.setdefault((t, kind), []).append(got)
    print(f"\n{len(falls)} falls; righted within {args.steps} steps (upright: up-z >= {UPRIGHT}, height >= {HEIGHT}, "
          f"{HOLD} steps), per tilt where the recovery starts:")
    for t in args.thresholds:
        cells = []
        for kind in dict.fromkeys(k for k, _ in kinds):
            got = [g for (tt, kk), v in table.items() if tt == t and kk == kind for g in v]
            ok = [g for g in got if g is not None]
            cells.append(f"{kind} {len(ok)}/{len(got)}" + (f" ({np.median(ok):.0f} steps)" if ok else ""))
        print(f"  up-z < {t}: " + ", ".join(cells))
    if args.out:
        Path(args.out).write_text(json.dumps([{"threshold": t, "recovery": kind, "steps": v}
                                              for (t, kind), v in sorted(table.items())], indent=1))


if __name__ == "__main__":
    main()
