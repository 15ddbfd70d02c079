"""InK-BWTS's planning time as the knowledge grid grows (issue 12, part 4), through the user's command:

    python -m ink.run planner=bwts env=pointenv env.layout=hard lowlevel=scripted env.resolution=R seed=S \
        planner.backend=B

for R = 1, 2, 3 (11 x 11, 22 x 22, 33 x 33 knowledge cells), seeds 0..N-1 and the compiled (c) and
Python tree searches. Planning seconds are summed from each run's trace (``/subgoal`` records); steps
and samples come from its ``/episode`` record. The runs are bimodal (the agent either finds the free
bottom/right edge of the Hard maze or explores the inside), so the table gives the mean and the worst
run of each mode apart.

    python benchmarks/ink_bwts_growth.py [--seeds 10] [--resolutions 1 2 3] [--backends c python] [--out F.json]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from tqdm import tqdm

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ink.trace import read_trace


def one_run(resolution: int, backend: str, seed: int, logs: Path) -> dict:
    cmd = [sys.executable, "-m", "ink.run", "planner=bwts", "env=pointenv", "env.layout=hard", "lowlevel=scripted",
           f"env.resolution={resolution}", f"seed={seed}", f"planner.backend={backend}", f"logs_dir={logs}"]
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    trace = read_trace(logs / "run.mcap")
    episode = trace.on("/episode")[-1]
    subgoals = trace.on("/subgoal")
    return {"resolution": resolution, "backend": backend, "seed": seed, "exit": done.returncode,
            "outcome": episode.outcome, "steps": episode.steps, "samples": episode.samples,
            "planning_seconds": sum(s.seconds for s in subgoals), "iterations": sum(s.work for s in subgoals),
            "command": " ".join(cmd[1:-1])}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--resolutions", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--backends", nargs="+", default=["c", "python"])
    ap.add_argument("--out", default="")
    args = ap.parse_args()
    if args.seeds < 1:
        raise SystemExit("--seeds must be >= 1")
    jobs = [(r, b, s) for r in args.resolutions for b in args.backends for s in range(args.seeds)]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for r, b, s in tqdm(jobs, desc="ink.run", unit="run"):
            rows.append(one_run(r, b, s, Path(tmp) / f"{r}-{b}-{s}"))
    print(f"{'grid':>7} {'search':>6} {'runs':>4} {'reached':>7} {'steps':>7} {'samples':>8} "
          f"{'plan s mean':>11} {'plan s max':>10} {'long runs':>9} {'long plan s max':>15}")
    for r in args.resolutions:
        for b in args.backends:
            got = [x for x in rows if x["resolution"] == r and x["backend"] == b]
            sec = np.array([x["planning_seconds"] for x in got])
            steps = np.array([x["steps"] for x in got])
            long = steps > 40 * r  # the mode that explores the maze's inside (the runs)
            n = 11 * r
            print(f"{f'{n}x{n}':>7} {b:>6} {len(got):>4} {sum(x['outcome'] == 'reached' for x in got):>7} "
                  f"{steps.mean():>7.1f} {np.mean([x['samples'] for x in got]):>8.1f} {sec.mean():>11.3f} "
                  f"{sec.max():>10.3f} {int(long.sum()):>9} {(sec[long].max() if long.any() else float('nan')):>15.3f}")
    if args.out:
        Path(args.out).write_text(json.dumps(rows, indent=1))
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
