"""The recorder never loses or mislabels a run: concurrent runs, cuts, interrupts, bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from ink.trace import read_trace

ROOT = Path(__file__).resolve().parent.parent


def test_runs_started_together_get_their_own_directories_and_traces(tmp_path):
    # a shell loop or a Slurm array starts runs in the same second
    procs = [subprocess.Popen([sys.executable, "-m", "ink.run", "env=pointenv", "env.layout=hard", "goals=200",
                               "lowlevel=scripted", f"seed={s}", f"logs_dir={tmp_path}"], cwd=ROOT,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for s in (0, 1, 2)]
    outs = [p.communicate(timeout=180) for p in procs]
    assert [p.returncode for p in procs] == [0, 0, 0], outs
    dirs = sorted(p.parent for p in (tmp_path / "runs").rglob("trace.mcap"))
    assert len(dirs) == 3 and len({d.name for d in dirs}) == 3
    seeds = set()
    for d in dirs:
        trace = read_trace(d / "trace.mcap")
        assert not trace.truncated and len([m for m in trace.on("/episode") if m.outcome == "reached"]) == 200
        assert json.loads((d / "result.json").read_text())["goals_reached"] == 200
        assert (d / ".hydra" / "overrides.yaml").is_file()
        seeds.add(next(ln for ln in trace.metadata["config"]["yaml"].splitlines() if ln.startswith("seed:")))
    assert seeds == {"seed: 0", "seed: 1", "seed: 2"}
    latest = read_trace(tmp_path / "run.mcap")  # one complete trace of one of them
    assert not latest.truncated and (tmp_path / "run.mcap").read_bytes() in [(d / "trace.mcap").read_bytes() for d in dirs]


def test_compare_on_a_cut_trace_leaves_the_unfinished_goal_out_and_says_so(tmp_path):
    from ink.build import compose
    from ink.run import record

    trace = tmp_path / "t.mcap"
    record(compose(["env=pointenv", "env.layout=hard", "goals=20", "lowlevel=scripted"]), trace)
    data = trace.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:len(data) // 2])
    out = tmp_path / "rows.json"
    res = subprocess.run([sys.executable, "-m", "replay", "compare", str(cut), "--planners", "dstar", "--out", str(out)],
                         cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    warning = [ln for ln in res.stderr.splitlines() if "left out of the rows" in ln]
    assert len(warning) == 1 and "truncated" in warning[0] and "(cut off)" in warning[0]
    rows = json.loads(out.read_text())
    recorded = [r for r in rows if r["mode"] == "recorded"]
    closed = [r for r in rows if r["mode"] == "closed_loop"]
    finished = [m for m in read_trace(cut).on("/episode") if m.outcome != "running"]
    assert 0 < len(recorded) == len(finished) < 20 and len(closed) == len(recorded)
    # the recorded planner reproduces itself on every goal that finished
    assert [r["steps"] for r in recorded] == [r["steps"] for r in closed]
