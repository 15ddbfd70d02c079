"""Steps per second of the point env with random actions (one process, pure Python stepping).

    python benchmarks/pointenv_speed.py
"""

from __future__ import annotations

import time

import numpy as np

from ink.envs.layouts import load_layout
from ink.envs.pointenv import PointEnv

if __name__ == "__main__":
    env = PointEnv(load_layout("four_rooms"), resize=2, noise=0.1, substeps=10)
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (100_000, 2)).tolist()
    t0 = time.perf_counter()
    for a in actions:
        env.step(a)
    dt = time.perf_counter() - t0
    print(f"pointenv four_rooms: {len(actions) / dt:,.0f} steps/s ({len(actions)} random steps in {dt:.2f} s)")
