"""Inputs that were accepted and should be refused, or counted twice (issue 46, item 4): each a
one-line refusal with exit 2 before any work, through the command a user types."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = ROOT / "tests" / "data" / "golden"


def cli(*args: str, cwd: Path = ROOT, timeout: int = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", *args], cwd=cwd, capture_output=True, text=True, timeout=timeout)


@pytest.mark.parametrize("args, needle", [
    (["ink.run", "logs_dir="], "logs_dir: must name a directory"),
    (["ink.bench", "symbolic", "--start", "0", "0", "--goal", "0", "0"], "--start 0 0 --goal 0 0: the same cell"),
    (["ink.bench", "continuous", "--env", "pointenv", "--goals", "-1"], "argument --goals: must be >= 0, got -1"),
    (["replay", "compare", str(GOLDEN / "grid-dstar.mcap"), "--time-limit", "-1"], "argument --time-limit: must be"),
])
def test_a_bad_input_is_refused_in_one_line_before_any_work(args, needle, tmp_path):
    res = cli(*args, cwd=tmp_path)
    assert res.returncode == 2 and needle in res.stderr and "Traceback" not in res.stderr, res.stderr
    assert not list(tmp_path.iterdir())  # nothing made (before: logs_dir= wrote /runs/...)


def test_a_logs_directory_counts_each_run_once_not_its_latest_copy_again(tmp_path):
    for seed in (0, 1):
        assert cli("ink.run", f"seed={seed}", f"logs_dir={tmp_path}").returncode == 0
    assert (tmp_path / "run.mcap").is_file()  # the latest run's copy, beside the runs
    res = cli("replay", str(tmp_path))
    assert res.returncode == 0 and res.stdout.splitlines()[-1].startswith("2 traces"), res.stdout


@pytest.mark.parametrize("overrides, needle", [
    (["planner=bamcp", "planner.prior=0"], "planner.prior: p(free) of an unknown cell must be in (0, 1]"),
    (["planner=bwts", "planner.sparse_beyond=-3"], "planner.sparse_beyond: "),
    (["planner=bwts", "planner.c_e=inf"], "planner.c_e: the LCB exploration constant must be > 0 and finite"),
    (["planner=bwts", "planner.offsets=[1000]"], "planner.offsets: [1000] on a 10 x 10 map"),
    (["env=pointenv", "env.noise=1e9"], "env.noise: the action noise std must be in [0, 1]"),
])
def test_an_option_accepted_without_a_word_is_refused(overrides, needle, tmp_path):
    res = cli("ink.run", *overrides, f"logs_dir={tmp_path}")
    assert res.returncode == 2 and needle in res.stderr and "Traceback" not in res.stderr, res.stderr
    assert not list(tmp_path.rglob("*.mcap"))


def test_inkbwts_default_offsets_still_run_on_a_map_smaller_than_the_largest(tmp_path):
    res = cli("ink.run", "planner=bwts", "env.world=empty", "env.shape=[5,5]", "env.goal=[4,4]", f"logs_dir={tmp_path}")
    assert res.returncode == 0, res.stderr
