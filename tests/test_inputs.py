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
    (["planner=bwts", "planner.margin=1000"], "planner.margin: 1000 cells on a 10 x 10 map: give at most 10"),
    (["env=pointenv", "env.noise=1e9"], "env.noise: the action noise std must be in [0, 1]"),
])
def test_an_option_accepted_without_a_word_is_refused(overrides, needle, tmp_path):
    res = cli("ink.run", *overrides, f"logs_dir={tmp_path}")
    assert res.returncode == 2 and needle in res.stderr and "Traceback" not in res.stderr, res.stderr
    assert not list(tmp_path.rglob("*.mcap"))


def test_an_option_error_of_a_plug_in_ends_as_a_built_in_ones_does(tmp_path):
    pytest.importorskip("ink_lrta")
    for overrides, needle in ((["planner=lrta", "planner.weight=3"], "planner.weight: must be in (0, 1]"),
                              (["planner=bwts", "planner.c_e=-5"], "planner.c_e: ")):
        res = cli("ink.run", *overrides, f"logs_dir={tmp_path}")
        first, last = res.stderr.strip().splitlines()
        assert res.returncode == 2 and needle in first and last.startswith("(no trace written; "), res.stderr
    assert not tmp_path.exists() or not list(tmp_path.rglob("*.mcap"))


def test_inkbwts_default_offsets_still_run_on_a_map_smaller_than_the_largest(tmp_path):
    res = cli("ink.run", "planner=bwts", "env.world=empty", "env.shape=[5,5]", "env.goal=[4,4]", f"logs_dir={tmp_path}")
    assert res.returncode == 0, res.stderr


NUMPY_PLANNER = '''
from dataclasses import dataclass
import numpy as np
from ink.core.grid import WALL, tie_order
from ink.core.search import astar
from ink.planners.base import Decision

@dataclass
class Schema:
    name: str = "np_planner:Numpy"
    subgoals: str = "cell"
    clearance: float = 0.1

class Numpy:
    """A* whose decisions are numpy values, as a planner built on arrays gives them."""
    Schema = Schema
    name = "np_planner:Numpy"
    def __init__(self, conf, task):
        self.half = False
    def reset(self, knowledge, start, goal):
        self.goal = goal
    def decide(self, knowledge, cell):
        r = astar(knowledge.cells != WALL, cell, self.goal, tie_order("URDL"))
        nxt = np.array(r.path[1], dtype=np.int64)
        if self.half:
            return Decision((float(nxt[0]) + 0.5, nxt[1]))
        return Decision((nxt[0], nxt[1]), expected_cost=np.float32(r.cost), work=np.int64(3),
                        path=[tuple(np.array(c, dtype=np.int32)) for c in r.path])

class Half(Numpy):
    Schema = Schema
    name = "np_planner:Half"
    def __init__(self, conf, task):
        self.half = True
'''


def test_numpy_values_in_a_decision_are_recorded_as_numbers_and_a_bad_one_names_the_planner_and_field(tmp_path):
    (tmp_path / "np_planner.py").write_text(NUMPY_PLANNER)
    res = cli("ink.run", "planner=np_planner:Numpy", "goals=2", f"logs_dir={tmp_path / 'logs'}", cwd=tmp_path)
    assert res.returncode == 0, res.stderr  # before: the trace writer's traceback, naming neither
    from ink.trace import read_trace

    sub = read_trace(tmp_path / "logs" / "run.mcap").on("/subgoal")[0]
    assert all(type(v) is int for v in sub.cell) and sub.work == 3 and isinstance(sub.expected_cost, float)
    res = cli("ink.run", "planner=np_planner:Half", f"logs_dir={tmp_path / 'logs2'}", cwd=tmp_path)
    assert res.returncode != 0 and "Traceback" not in res.stderr.split("planner np_planner:Half")[0], res.stderr
    assert "planner np_planner:Half returned Decision.subgoal=(0.5, " in res.stderr, res.stderr
    assert "expected a cell (x, y) of integers" in res.stderr


def test_a_plug_in_planners_inherited_options_are_checked_by_ink(tmp_path):
    (tmp_path / "np_planner.py").write_text(NUMPY_PLANNER)
    for option, needle in (("planner.subgoals=bogus", "planner.subgoals: use cell"),
                           ("planner.clearance=-3", "planner.clearance: must be in [0, 1) cells, got -3.0")):
        res = cli("ink.run", "planner=np_planner:Numpy", option, f"logs_dir={tmp_path / 'logs'}", cwd=tmp_path)
        assert res.returncode == 2 and needle in res.stderr and "Traceback" not in res.stderr, res.stderr


def test_the_report_of_two_halves_of_a_corpus_prints_what_one_compare_of_it_prints(tmp_path):
    """Twelve traces (directory order as text: 0, 1, 10, 11, 2, ...), split by number into halves."""
    import shutil

    kinds = ["grid-astar", "grid-dstar", "grid-bwts-hv", "grid-inkbwts", "grid-exact-h", "grid-fullgraph"]
    for i in range(12):
        for part in ("all", "h1" if i < 6 else "h2"):
            (tmp_path / part / str(i)).mkdir(parents=True)
            shutil.copy(GOLDEN / f"{kinds[i % 6]}.mcap", tmp_path / part / str(i) / "trace.mcap")
    args = ["--planners", "dstar", "astar", "--modes", "closed_loop"]
    whole = cli("replay", "compare", str(tmp_path / "all"), *args, "--out", str(tmp_path / "all.json"))
    for h in ("h1", "h2"):
        assert cli("replay", "compare", str(tmp_path / h), *args, "--out", str(tmp_path / f"{h}.json")).returncode == 0
    merged = cli("replay", "report", str(tmp_path / "h1.json"), str(tmp_path / "h2.json"))
    body = [ln for ln in whole.stdout.splitlines() if not ln.startswith("wrote ")]
    assert whole.returncode == 0 and merged.returncode == 0, whole.stderr + merged.stderr
    assert merged.stdout.splitlines() == body  # before: the notes in another order (and other interval digits)


def test_a_basic_sweep_announces_its_directory_once_and_its_jobs_are_there(tmp_path):
    res = cli("ink.run", "-m", "seed=0,1", f"logs_dir={tmp_path}")
    said = [ln for ln in res.stdout.splitlines() + res.stderr.splitlines() if "sweep output dir" in ln]
    assert res.returncode == 0 and len(said) == 1, res.stdout + res.stderr  # before: none with the basic launcher
    sweep = Path(said[0].split("sweep output dir : ", 1)[1].strip())
    assert sorted(p.parent.name for p in sweep.glob("*/trace.mcap")) == ["0", "1"]


@pytest.mark.parametrize("name", ["a/b", "../../x", ".hidden", ""])
def test_a_training_name_that_is_not_a_plain_name_is_refused(name, tmp_path):
    res = cli("ink.train", "env=pointenv", f"name={name}", "train.total_steps=10", f"logs_dir={tmp_path / 'logs'}",
              cwd=tmp_path)
    assert res.returncode == 2 and "is not a plain name" in res.stderr and "Traceback" not in res.stderr, res.stderr
    assert not (tmp_path / "logs" / "train").exists() and not (tmp_path / "x").exists()  # before: train/a/b/


def _sb3_zip(path: Path, state: dict) -> Path:
    import io
    import zipfile

    import torch

    buf = io.BytesIO()
    torch.save(state, buf)
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("policy.pth", buf.getvalue())
    return path


def test_an_sb3_model_that_does_not_fit_the_env_is_refused_before_the_run(tmp_path):
    import torch

    def ppo(n_in: int, n_out: int, log_std: bool) -> dict:
        state = {"mlp_extractor.policy_net.0.weight": torch.zeros(8, n_in), "mlp_extractor.policy_net.0.bias": torch.zeros(8),
                 "action_net.weight": torch.zeros(n_out, 8), "action_net.bias": torch.zeros(n_out)}
        return {**state, "log_std": torch.zeros(n_out)} if log_std else state

    # PointMaze's dict observation: achieved_goal 2 + desired_goal 2 + observation 4 = 8 values, 2 actions
    for name, state, needle in (("discrete", ppo(8, 4, False), "a discrete-action PPO / A2C policy"),
                                ("wide", ppo(5, 2, True), "takes 5 observation values, the env gives 8")):
        model = _sb3_zip(tmp_path / f"{name}.zip", state)
        res = cli("ink.run", "env=pointmaze", "lowlevel=sb3", f"lowlevel.path={model}", f"logs_dir={tmp_path / name}")
        assert res.returncode == 2 and needle in res.stderr and "Traceback" not in res.stderr, res.stderr
        assert not list((tmp_path / name).rglob("*.mcap"))  # before: a traceback and a trace (or the step cap)
    fits = _sb3_zip(tmp_path / "fits.zip", ppo(8, 2, True))
    res = cli("ink.run", "env=pointmaze", "lowlevel=sb3", f"lowlevel.path={fits}", "env.executor.budget=20",
              f"logs_dir={tmp_path / 'fits'}")
    assert res.returncode in (0, 4, 5) and "Traceback" not in res.stderr, res.stderr


def test_a_sorb_trace_among_the_golden_ones_is_noted_once_and_fails_no_row():
    res = cli("replay", "compare", *map(str, sorted(GOLDEN.glob("*.mcap"))), "--planners", "dstar", timeout=300)
    assert res.returncode == 0 and "FAILED" not in res.stdout, res.stdout[-3000:]  # the docs' example; before: exit 1
    notes = [ln for ln in res.stderr.splitlines() if "does not plan on the knowledge map" in ln]
    assert len(notes) == 1 and "pointenv-sorb.mcap" in notes[0], res.stderr[-2000:]


def test_a_relative_model_path_is_found_again_by_its_hash_from_elsewhere(tmp_path):
    import shutil

    import torch

    run_dir, other = tmp_path / "here", tmp_path / "elsewhere"
    run_dir.mkdir()
    other.mkdir()
    state = {"mlp_extractor.policy_net.0.weight": torch.ones(8, 8) * 0.01, "mlp_extractor.policy_net.0.bias": torch.zeros(8),
             "action_net.weight": torch.ones(2, 8) * 0.1, "action_net.bias": torch.zeros(2), "log_std": torch.zeros(2)}
    _sb3_zip(run_dir / "model.zip", state)
    res = cli("ink.run", "env=pointmaze", "lowlevel=sb3", "lowlevel.path=model.zip", "env.executor.budget=20",
              "logs_dir=logs", cwd=run_dir)
    assert res.returncode in (0, 4, 5), res.stderr
    trace = run_dir / "logs" / "run.mcap"
    from ink.trace import read_trace

    assert read_trace(trace).metadata["lowlevel"]["checkpoint"] == str(run_dir / "model.zip")  # resolved
    rep = cli("replay", "reproduce", str(trace), cwd=other)  # before: no model.zip here, the re-run failed
    assert rep.returncode == 0 and "identical" in rep.stdout, rep.stdout + rep.stderr
    assert f"lowlevel.path=model.zip is not here; using {run_dir / 'model.zip'}" in rep.stderr
    moved = tmp_path / "bundle"
    moved.mkdir()
    shutil.copy(trace, moved / "run.mcap")
    shutil.move(run_dir / "model.zip", moved / "model.zip")  # a results bundle: the trace and its model together
    rep = cli("replay", "reproduce", str(moved / "run.mcap"), cwd=other)
    assert rep.returncode == 0 and f"using {moved / 'model.zip'}, whose SHA-256 is the recorded one" in rep.stderr, rep.stderr
    state["action_net.bias"] = torch.ones(2)  # another model under the name: not used
    _sb3_zip(moved / "model.zip", state)
    rep = cli("replay", "reproduce", str(moved / "run.mcap"), cwd=other)
    assert rep.returncode == 2 and "lowlevel.path" in rep.stderr and "Traceback" not in rep.stderr, rep.stderr


def test_a_maze_map_module_assignment_is_read_as_a_literal_and_never_run(tmp_path):
    (tmp_path / "my_maze.py").write_text("MAP = [[1, 1, 1, 1, 1],\n       [1, 0, 0, 0, 1],\n       [1, 0, 1, 0, 1],\n"
                                         "       [1, 0, 0, 0, 1],\n       [1, 1, 1, 1, 1]]\n")
    res = cli("ink.run", "env=pointenv", "lowlevel=scripted", f"env.layout={tmp_path / 'my_maze.py'}",
              f"logs_dir={tmp_path / 'logs'}")
    assert res.returncode == 0, res.stderr  # before: "unknown character 'M'"
    (tmp_path / "run_me.py").write_text(f"MAP = [[1, 1]]\nopen({str(tmp_path / 'ran')!r}, 'w')\n")
    res = cli("ink.run", "env=pointenv", "lowlevel=scripted", f"env.layout={tmp_path / 'run_me.py'}",
              f"logs_dir={tmp_path / 'logs'}")
    assert res.returncode == 2 and "not a maze_map literal" in res.stderr and not (tmp_path / "ran").exists()


def test_env_ogbench_without_the_extra_says_what_to_install(tmp_path):
    import importlib.util

    if importlib.util.find_spec("ogbench") is not None:
        pytest.skip("ogbench is installed here (tests/test_ogbench.py runs it)")
    res = cli("ink.run", "env=ogbench", "lowlevel=scripted", f"logs_dir={tmp_path}")
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.strip() == ("error: OGBench's mazes need the ogbench package: pip install -c requirements.lock "
                                  "-e \".[ogbench]\" (no trace written)")
