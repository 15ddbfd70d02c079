"""Weighted worlds (issue #37): when a skewed prior over the worlds matters, on the symbolic families.

    python benchmarks/weighted_worlds.py --families h v hv --skews doors_low:4 doors_high:4 doors_high:16 \\
        --draws 10000 --seeds 2 --out benchmarks/results/weighted_worlds.json

For each family (W_h, W_v, W_hv on 10 x 10, (0, 0) -> (9, 9)) and skew (a ``planner.weights``
rule, :mod:`ink.core.weighting`): the true world is drawn ``--draws`` times from the skewed
distribution (seeded), and each planner runs in it as ``python -m ink.run planner=P
planner.belief=FAMILY env.world=WORLD seed=S`` runs it (draw d takes seed d mod ``--seeds``), so
every planner meets the same worlds and the runs pair up. Planners: D* Lite; BWTS with the
uniform prior (what it did before weights); BWTS with the skew (``planner.weights=SKEW``); the
paper's BAMCP (per-cell prior 0.6, no structure); BAMCP over the same weighted set
(``planner.transitions=worlds``, shortest-path rollouts); and for reference C*_w (the exact optimum
under the skew) and C* (under the uniform prior, evaluated under the skew: the uniform optimum's
policy). Each planner's runs are made once per (world, seed) and the draws index them; the
expectation under the skew is also computed exactly over all worlds (``expected``) beside the
draws' mean. Prints the table and the paired differences against weighted BWTS (95% bootstrap
intervals, ``ink.bench.paired``).
"""

from __future__ import annotations

import argparse
import functools
import json
import time
from pathlib import Path

import numpy as np

from ink.bench.paired import paired_difference
from ink.build import Seeds, build_planner
from ink.compose import compose
from ink.config import validate
from ink.core.weighting import weighting
from ink.envs.priors import named_belief
from ink.loop.evaluate import evaluate
from ink.planners.exact import ExactSolver

START, GOAL = (0, 0), (9, 9)


def planners(skew: str) -> dict[str, list[str]]:
    """label -> the ``python -m ink.run`` overrides of its runs (``planner.belief`` added per family)."""
    return {
        "D*": ["planner=dstar"],
        "BWTS uniform": ["planner=bwts", "planner.belief={family}"],
        "BWTS weighted": ["planner=bwts", "planner.belief={family}", f"planner.weights={skew}"],
        "BAMCP (per-cell 0.6)": ["planner=bamcp"],
        "BAMCP weighted worlds": ["planner=bamcp", "planner.belief={family}", "planner.transitions=worlds",
                                  f"planner.weights={skew}", "planner.rollout=shortest"],
        "exact C* policy": ["planner=exact", "planner.belief={family}"],
        "exact C*_w policy": ["planner=exact", "planner.belief={family}", f"planner.weights={skew}"],
    }


DETERMINISTIC = ("D*", "exact C* policy", "exact C*_w policy")


@functools.cache
def _steps(overrides: tuple[str, ...], family: str, seed: int) -> np.ndarray:
    return steps_per_world(list(overrides), family, seed)


def steps_per_world(overrides: list[str], family: str, seed: int) -> np.ndarray:
    """Steps in every world of the family, the planner built from ``overrides`` as ink.run builds it
    (a planner that does not take the skew runs once per family and seed: :func:`_steps`)."""
    belief = named_belief(family, start=START, goal=GOAL)
    ov = [o.format(family=family) for o in overrides]
    rc = validate(compose([*ov, "env.start=[0,0]", "env.goal=[9,9]", f"seed={seed}"]))
    planner = build_planner(rc.planner, "grid", belief.shape, START, GOAL, Seeds.of(seed).planner)
    ev = evaluate(planner, belief, START, GOAL, step_cap=rc.step_cap)
    failed = [w.label for w in ev.worlds if w.outcome != "reached"]
    if failed:  # counted where it stopped (the step cap), as the symbolic bench counts them
        print(f"{' '.join(ov)} seed={seed}: {len(failed)} of {len(belief)} worlds not reached "
              f"(e.g. {failed[0]}): their steps count to where they stopped", flush=True)
    return ev.steps


def run(args: argparse.Namespace) -> list[dict]:
    rows = []
    for family in args.families:
        belief = named_belief(family, start=START, goal=GOAL)
        for skew in args.skews:
            probs = belief.with_weights(weighting(skew, belief.labels, belief.shape)).probabilities
            rng = np.random.default_rng(args.seed)
            draws = rng.choice(len(belief), size=args.draws, p=probs)
            seeds_of_draw = np.arange(args.draws) % args.seeds
            c_w = ExactSolver(belief.with_weights(probs), GOAL, node_budget=10**8).value(START)
            c_u = ExactSolver(belief, GOAL, node_budget=10**8).value(START)
            per: dict[str, np.ndarray] = {}
            for label, ov in planners(skew).items():
                t0 = time.perf_counter()
                n_seeds = 1 if label in DETERMINISTIC else args.seeds
                table = np.stack([_steps(tuple(ov), family, s) for s in range(n_seeds)])  # [seed, world]
                per[label] = table[seeds_of_draw % n_seeds, draws]
                expected = float(table.mean(0) @ probs)
                print(f"{family} {skew}: {label}: expected {expected:.3f}, draws {per[label].mean():.3f} "
                      f"({time.perf_counter() - t0:.1f} s)", flush=True)
                rows.append({"family": family, "skew": skew, "planner": label, "expected": expected,
                             "draws_mean": float(per[label].mean()), "n_draws": args.draws, "seeds": n_seeds,
                             "c_star_w": c_w, "c_star": c_u, "command": " ".join(o.format(family=family) for o in ov),
                             "steps": table.tolist(), "worlds": list(belief.labels), "probabilities": probs.tolist()})
            for row in rows[-len(per):]:
                if row["planner"] != "BWTS weighted":
                    row["paired_weighted_bwts_minus_this"] = paired_difference(per["BWTS weighted"], per[row["planner"]])
    return rows


def table(rows: list[dict]) -> str:
    out = ["| family | skew | planner | expected under the skew | draws: mean | x C*_w | weighted BWTS - this, paired (95% CI) |",
           "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        p = r.get("paired_weighted_bwts_minus_this")
        pair = "-" if p is None else f"{p['difference']:+.3f} [{p['difference_ci'][0]:+.3f}, {p['difference_ci'][1]:+.3f}]"
        out.append(f"| {r['family']} | {r['skew']} | {r['planner']} | {r['expected']:.3f} | {r['draws_mean']:.3f} | "
                   f"{r['expected'] / r['c_star_w']:.4f} | {pair} |")
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--families", nargs="+", default=["h", "v", "hv"])
    ap.add_argument("--skews", nargs="+", default=["doors_low:4", "doors_high:4", "doors_high:16"])
    ap.add_argument("--draws", type=int, default=10000)
    ap.add_argument("--seeds", type=int, default=2, help="seeds of the stochastic planners (draw d takes seed d mod this)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the draws")
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    if args.draws < 1 or args.seeds < 1:
        raise SystemExit("error: --draws and --seeds must be >= 1")
    rows = run(args)
    print(table(rows))
    if args.out:
        args.out.write_text(json.dumps(rows, indent=1))
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
