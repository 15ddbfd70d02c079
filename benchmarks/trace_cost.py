"""What tracing costs: a run untraced, traced without and with the visual channels
(:mod:`ink.trace.visual`), and trace bytes per env step.

    python benchmarks/trace_cost.py [OVERRIDES...]   (default: env=pointenv env.layout=hard goals=75)
    python benchmarks/trace_cost.py env=antmaze      the AntMaze run (a minute or two each)

All runs go through ``ink.run``'s own path (``ink.build.build`` + ``ink.run.execute`` /
``ink.record.record``); the untraced one drops every message. Best of ``--repeat`` runs each,
interleaved. The visual channels' targets (issue #48): trace size <= 1.3x and run time <= 1.05x
of the trace without them.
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

DEFAULT = ["env=pointenv", "env.layout=hard", "goals=75"]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("overrides", nargs="*", default=DEFAULT)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    cfg = compose(args.overrides)
    plain = compose([*args.overrides, "visual=false"])
    times: dict[str, list[float]] = {"untraced": [], "traced": [], "visual": []}
    sizes: dict[str, int] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            results = execute(build(cfg), discard)
            times["untraced"].append(time.perf_counter() - t0)
            for name, c in (("traced", plain), ("visual", cfg)):
                path = Path(tmp) / f"{name}.mcap"
                t0 = time.perf_counter()
                record(c, path)
                times[name].append(time.perf_counter() - t0)
                sizes[name] = path.stat().st_size
    best = {k: min(v) for k, v in times.items()}
    samples = sum(r.samples for r in results)
    print(f"run: python -m ink.run {' '.join(args.overrides)}   ({samples:,} env steps; best of {args.repeat})")
    print(f"untraced {best['untraced']:.3f} s; traced {best['traced']:.3f} s (ratio {best['traced'] / best['untraced']:.3f}); "
          f"with the visual channels {best['visual']:.3f} s (ratio to traced {best['visual'] / best['traced']:.3f})")
    print(f"trace {sizes['traced']:,} bytes ({sizes['traced'] / samples:.1f} per step); with the visual channels "
          f"{sizes['visual']:,} bytes (ratio {sizes['visual'] / sizes['traced']:.3f})")


if __name__ == "__main__":
    main()
