"""The golden corpus: one small trace per env x planner family, recorded by ``python -m ink.run``'s
own path (``ink.run.record``) and committed in ``tests/data/golden/``. ``tests/test_golden.py``
re-executes each from the trace alone (``replay reproduce``) and requires the same messages, one
for one: a change that alters a run fails there.

    python tests/golden.py               re-record every trace
    python tests/golden.py NAME...       re-record these (names below)

A change that alters a golden trace re-records it and says why in its commit.
"""

from __future__ import annotations

import sys
from pathlib import Path

DATA = Path(__file__).resolve().parent / "data" / "golden"

#: name -> the ``python -m ink.run`` overrides of its run
CORPUS: dict[str, list[str]] = {
    "grid-astar": ["planner=astar", "env.world=v:6:1"],
    "grid-dstar": ["planner=dstar", "env.world=h:3:5", "goals=3"],
    "grid-bwts-hv": ["planner=bwts", "planner.belief=hv", "env.world=v:4:2", "seed=3"],
    "grid-inkbwts": ["planner=bwts", "env.world=h:5:8", "planner.iterations=300", "seed=1"],
    "grid-bamcp": ["planner=bamcp", "env.world=h:3:5", "planner.simulations=100", "seed=2"],
    "grid-exact-h": ["planner=exact", "planner.belief=h", "env.world=h:3:5"],
    "grid-fullgraph": ["planner=fullgraph", "env.world=v:4:2"],
    "pointenv-dstar": ["env=pointenv", "env.layout=hard", "goals=3"],
    "pointenv-scripted-dstar": ["env=pointenv", "env.layout=medium", "goals=5", "lowlevel=scripted", "seed=4"],
    "pointenv-bwts-w3": ["env=pointenv", "env.layout=four_rooms@12", "planner=bwts", "planner.belief=w3", "env.start=[2,6]",
                         "env.goal=[6,7]"],
    "pointenv-fullgraph": ["env=pointenv", "env.layout=four_rooms", "planner=fullgraph"],
    "pointenv-sorb": ["env=pointenv", "env.layout=four_rooms", "planner=sorb", "lowlevel.checkpoint=pointenv_critic",
                      "planner.explore_samples=1000", "planner.nodes=200"],
    "pointmaze-dstar": ["env=pointmaze"],
    "antmaze-dstar": ["env=antmaze"],
    "antmaze-bwts": ["env=antmaze", "planner=bwts"],
}


def record_golden(name: str) -> Path:
    from ink.compose import compose
    from ink.record import record

    path = DATA / f"{name}.mcap"
    record(compose(CORPUS[name]), path)
    return path


def main(names: list[str]) -> None:
    unknown = [n for n in names if n not in CORPUS]
    if unknown:
        sys.exit(f"error: not in the golden corpus: {', '.join(unknown)}; choose from {', '.join(CORPUS)}")
    for name in names or list(CORPUS):
        path = record_golden(name)
        print(f"{path.relative_to(DATA.parent.parent.parent)}: {path.stat().st_size:,} bytes")


if __name__ == "__main__":
    main(sys.argv[1:])
