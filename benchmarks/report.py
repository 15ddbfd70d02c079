"""Print the markdown tables of benchmarks/results/*.json (what docs/results.md shows).

    python benchmarks/report.py
"""

from __future__ import annotations

import json
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"


def load(name: str) -> list[dict]:
    path = RESULTS / name
    return json.loads(path.read_text()) if path.is_file() else []


def symbolic() -> str:
    rows = []
    for f in ("dstar_exact.json", "dstar_hv.json", "bwts.json", "bamcp_0.6.json", "bamcp_0.9.json", "bamcp_1.0.json"):
        rows += load(f)
    table: dict[str, dict[str, dict]] = {}
    for r in rows:
        table.setdefault(r["planner"], {})[r["worlds"]] = r
    out = ["| planner | W_h | W_v | W_hv | s / world (h, v, hv) | seeds | paper W_h / W_v / W_hv |",
           "| --- | --- | --- | --- | --- | --- | --- |"]
    for planner, by in table.items():
        cells, secs, paper = [], [], []
        for w in ("h", "v", "hv"):
            r = by.get(w)
            if r is None:
                cells.append("-"), secs.append("-"), paper.append("-")
                continue
            fail = f" ({r['failures']} capped)" if r["failures"] else ""
            std = f" +- {r['std_steps']:.2f}" if r["seeds"] > 1 else ""
            cells.append(f"{r['mean_steps']:.2f}{std}{fail}")
            secs.append(f"{r['seconds_per_world']:.3f}")
            paper.append(f"{r['paper_mean_steps']:.2f}" if r["paper_mean_steps"] is not None else "-")
        seeds = max(r["seeds"] for r in by.values())
        out.append(f"| {planner} | {' | '.join(cells)} | {', '.join(secs)} | {seeds} | {' / '.join(paper)} |")
    return "\n".join(out)


def _reached_only(r: dict) -> str:
    """Samples over the runs that reached the goal (older result files: only when all did)."""
    if "reached_samples_mean" not in r and r["reached_first"] == r["runs"]:
        r = {**r, "reached_samples_mean": r["first_goal_samples_mean"], "reached_samples_std": r["first_goal_samples_std"]}
    if r.get("reached_samples_mean") is None:
        return "-"
    return f"{r['reached_samples_mean']:.1f} +- {r['reached_samples_std']:.1f}"


def continuous(name: str) -> str:
    rows = load(name)
    out = ["| env | layout | planner | runs | reached | samples, first goal | (reached runs only) | paper "
           "| samples after N goals | paper |",
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        after = (f"{r['after_goals_samples_mean']:.1f} +- {r['after_goals_samples_std']:.1f} (N={r['goals']})"
                 if r["goals"] else "-")
        out.append(f"| {r['env']} | {r['layout']} | {r['planner']} | {r['runs']} | {r['reached_first']} | "
                   f"{r['first_goal_samples_mean']:.1f} +- {r['first_goal_samples_std']:.1f} | "
                   f"{_reached_only(r)} | "
                   f"{r['paper_first'] if r['paper_first'] is not None else '-'} | {after} | "
                   f"{r['paper_after'] if r['paper_after'] is not None else '-'} |")
    return "\n".join(out)


if __name__ == "__main__":
    print(symbolic())
    for f in ("ink_pointenv.json", "ink_pointmaze.json", "ink_antmaze.json"):
        if load(f):
            print()
            print(continuous(f))
