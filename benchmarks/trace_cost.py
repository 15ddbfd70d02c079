"""What tracing costs: a run traced vs the same run untraced, and trace bytes per env step.

    python benchmarks/trace_cost.py [OVERRIDES...]   (default: env=pointenv env.layout=hard goals=300 lowlevel=scripted)

Both runs go through ``ink.run``'s own path (``ink.build.build`` + ``ink.run.execute``); the
untraced one drops every message. Best of ``--repeat`` runs each, alternating.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from ink.build import build
from ink.compose import compose
from ink.loop.agent import discard
from ink.record import execute, record

DEFAULT = ["env=pointenv", "env.layout=hard", "goals=300", "lowlevel=scripted"]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("overrides", nargs="*", default=DEFAULT)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    cfg = compose(args.overrides)
    traced, untraced = [], []
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "t.mcap"
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            results = execute(build(cfg), discard)
            untraced.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            record(cfg, path)
            traced.append(time.perf_counter() - t0)
        size = path.stat().st_size
    samples = sum(r.samples for r in results)
    print(f"run: python -m ink.run {' '.join(args.overrides)}")
    print(f"untraced {min(untraced):.3f} s, traced {min(traced):.3f} s (best of {args.repeat}): "
          f"ratio {min(traced) / min(untraced):.2f}")
    print(f"trace {size:,} bytes for {samples:,} env steps: {size / samples:.1f} bytes per step")


if __name__ == "__main__":
    main()
