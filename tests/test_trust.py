"""Records you can trust (the issue's 20 findings): one sweep stays one sweep, a corrupted trace is
never read as sound, a row never claims what did not run, and every bad input or failed write is
one line before or at the point it happens.

Each test goes through the path a user takes (``python -m ink.run`` / ``python -m replay`` /
``python -m ink.bench`` in a subprocess, or the function they call) and checks what it prints,
writes and exits with.
"""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ink.compose import compose, config_error
from ink.loop import outcome as O
from ink.record import record
from ink.trace import TraceWriteError, TraceWriter, read_trace

ROOT = Path(__file__).resolve().parent.parent
POINT = ["env=pointenv", "env.layout=four_rooms", "lowlevel=scripted"]


def cli(*args: str, timeout: float = 300, env: dict | None = None) -> subprocess.CompletedProcess:
    """``python -m ARGS`` as a user runs it."""
    return subprocess.run([sys.executable, "-m", *args], cwd=ROOT, capture_output=True, text=True, timeout=timeout,
                          env=env)


@pytest.fixture(scope="module")
def grid_trace(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("grid") / "dstar.mcap"
    record(compose(["planner=dstar", "env.world=h:3:5", "goals=3"]), path)
    return path


@pytest.fixture(scope="module")
def point_trace(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("point") / "dstar.mcap"
    record(compose(["planner=dstar", *POINT, "goals=4", "seed=2"]), path)
    return path


def one_line_exit_2(res: subprocess.CompletedProcess, *needles: str) -> None:
    assert res.returncode == 2, (res.returncode, res.stderr[-2000:])
    assert "Traceback" not in res.stderr, res.stderr[-2000:]
    for n in needles:
        assert n in res.stderr, (n, res.stderr[-2000:])


# -- 1, 2: one sweep, one directory; its own failures only ----------------------------------------


def test_a_parallel_sweep_lands_in_the_one_directory_it_announces_and_compare_reads_it(tmp_path):
    res = cli("ink.run", "-m", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2", "planner=dstar,bwts", "seed=0,1",
              *POINT, f"logs_dir={tmp_path}")
    assert res.returncode == 0, res.stderr[-2000:]
    sweeps = [p for p in (tmp_path / "multirun").glob("*/*") if p.is_dir()]
    assert len(sweeps) == 1, sweeps  # before: the announced one (multirun.yaml only) and one per worker
    announced = next(ln for ln in res.stdout.splitlines() + res.stderr.splitlines() if "sweep output dir" in ln)
    assert announced.split("sweep output dir : ")[1].strip() == str(sweeps[0])
    assert sorted(p.parent.name for p in sweeps[0].glob("*/trace.mcap")) == ["0", "1", "2", "3"]
    compared = cli("replay", "compare", str(sweeps[0]), "--modes", "open_loop")
    assert compared.returncode == 0, compared.stderr[-2000:]
    assert sum(ln.split()[3] == "bwts" for ln in compared.stdout.splitlines()[2:] if ln.split()) >= 1


def test_two_sweeps_at_once_in_one_logs_dir_each_report_only_their_own_jobs(tmp_path):
    good = subprocess.Popen([sys.executable, "-m", "ink.run", "-m", "planner=dstar,astar", "env.world=v:4:2",
                             f"logs_dir={tmp_path}"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    bad = subprocess.Popen([sys.executable, "-m", "ink.run", "-m", "planner=exact,bwts", "env.world=v:4:2",
                            f"logs_dir={tmp_path}"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _, good_err = good.communicate(timeout=300)
    _, bad_err = bad.communicate(timeout=300)
    assert good.returncode == 0, good_err[-2000:]  # before: it reported the other sweep's exact job and exited 1
    assert bad.returncode == O.EXIT_ERROR and "1 job(s) did not reach every goal" in bad_err, bad_err[-2000:]
    assert "planner=exact" in bad_err and "planner=dstar" not in bad_err


def test_minus_m_after_the_overrides_is_a_sweep_and_a_missing_launcher_names_its_extra(tmp_path):
    res = cli("ink.run", "planner=dstar,astar", "env.world=v:4:2", "-m", f"logs_dir={tmp_path}")
    assert res.returncode == 0, res.stderr[-2000:]
    assert len(list(tmp_path.glob("multirun/*/*/*/trace.mcap"))) == 2
    try:
        import hydra_plugins.hydra_submitit_launcher  # noqa: F401
    except ImportError:
        res = cli("ink.run", "-m", "hydra/launcher=submitit_slurm", "seed=0,1", f"logs_dir={tmp_path}")
        one_line_exit_2(res, 'pip install -e ".[slurm]"')
        assert len(res.stderr.strip().splitlines()) == 2


# -- 3, 17: a row never names a setting that did not run; bad candidates before any work ------------


@pytest.mark.parametrize("args,needle", [
    (["--set", "iterations=1", "--planners", "bwts"], "expected PLANNER.KEY=VALUE"),
    (["--set", "nope.x=1", "--planners", "bwts"], "'nope' is not a planner"),
    (["--set", "bwts.x=1", "--planners", "bwts"], "x"),
    (["--set", "bwts.iterations=1", "--planners", "dstar"], "bwts is not a candidate"),
    (["--set", "bwts.iterations=0", "--planners", "bwts"], "planner.iterations: must be >= 1"),
    (["--planners", "nope"], "--planners nope: not a planner"),
    (["--planners", "sorb"], "choose from astar"),
])
def test_compare_refuses_candidates_and_options_that_would_not_run_before_any_work(grid_trace, args, needle):
    res = cli("replay", "compare", str(grid_trace), *args)
    one_line_exit_2(res, needle)
    assert res.stdout == ""  # no table: nothing ran


def test_compare_set_labels_the_row_with_the_option_that_ran(grid_trace):
    from replay import compare as C
    from replay import report as R
    from replay.rebuild import load

    rec = load(grid_trace)
    overrides = C.candidate_overrides(["bwts.iterations=1"], ["bwts"])
    one = C.compare([rec], ["bwts"], overrides, ("open_loop",), progress=False)
    plain = C.compare([rec], ["bwts"], {"bwts": []}, ("open_loop",), progress=False)
    labelled = {R.candidate(r) for r in one if r.mode == "open_loop"}
    assert labelled == {"bwts[iterations=1]"}
    # the option ran: one iteration per tree decides otherwise than the default's 2000 somewhere
    assert [r.agreed for r in one if r.mode == "open_loop"] != [r.agreed for r in plain if r.mode == "open_loop"]


# -- 4: a '+' key nothing reads ----------------------------------------------------------------------


def test_an_appended_key_no_schema_has_is_refused_and_the_error_does_not_suggest_the_plus():
    problem = config_error(["planner=bwts", "+planner.iterationz=5"])
    assert problem and problem.startswith("planner.iterationz: not an option of planner=bwts") and "iterations" in problem
    problem = config_error(["planner.foo=1"])
    assert problem and "+planner.foo" not in problem and "planner.foo: not an option" in problem
    assert config_error(["+foo=1"]).startswith("foo: not an option of the run")


# -- 5: CRCs --------------------------------------------------------------------------------------


def test_no_flipped_bit_inside_a_chunk_is_read_as_sound(point_trace, tmp_path, chunk_spans):
    """Single-bit flips inside the chunks (before: 36 of 300 read with other content and no word):
    each is refused or warned about, never read silently as other content."""
    data, spans = point_trace.read_bytes(), chunk_spans(point_trace)
    sound = [(r.channel, r.message) for r in read_trace(point_trace).records]
    rng, bad = random.Random(0), tmp_path / "bad.mcap"
    for _ in range(60):
        lo, hi = rng.choice(spans)
        flipped = bytearray(data)
        flipped[rng.randrange(lo, hi)] ^= 1 << rng.randrange(8)
        bad.write_bytes(flipped)
        trace = read_trace(bad)
        got = [(r.channel, r.message) for r in trace.records]
        assert trace.warning or got == sound
        assert got == sound[:len(got)]  # what is used is a sound prefix: the bad chunk's messages are not


def test_a_bad_chunk_is_named_and_every_command_says_so_in_one_line(point_trace, tmp_path, chunk_spans):
    lo, hi = chunk_spans(point_trace)[-1]
    flipped = bytearray(point_trace.read_bytes())
    flipped[(lo + hi) // 2] ^= 0x10
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(flipped)
    trace = read_trace(bad)
    assert "fails its CRC" in trace.warning or "cannot be decompressed" in trace.warning
    assert "is corrupt" in trace.warning and trace.bad_chunk
    assert trace.from_cut_chunk == 0 and "chunk it cut" not in trace.warning  # nothing was cut: no messages from a cut
    for args in (["replay", "summary", str(bad)], ["replay", "compare", str(bad), "--modes", "open_loop"],
                 ["replay", "view", str(bad), "--save", str(tmp_path / "v.rrd")], ["replay", "reproduce", str(bad)]):
        res = cli(*args)
        assert sum("is corrupt" in ln for ln in res.stderr.splitlines()) == 1, (args, res.stderr[-2000:])
        assert "Traceback" not in res.stderr


def test_a_flip_in_the_recorded_config_fails_the_data_section_crc(grid_trace, tmp_path):
    start = bytes(grid_trace.read_bytes()).index(b"trace_name")  # inside the config metadata record, outside every chunk
    for k in range(8):  # several flips: a CRC compared by order (<, >=) rather than equality lets some through
        data = bytearray(grid_trace.read_bytes())
        data[start + 3 * k] ^= 1 << (k % 6)  # ASCII stays ASCII: the config still parses
        bad = tmp_path / f"meta{k}.mcap"
        bad.write_bytes(data)
        trace = read_trace(bad)
        assert any("data section fails its CRC" in c for c in trace.corrupt), (k, trace.warning)
        assert "is corrupt" in trace.warning and not trace.bad_chunk
    good = read_trace(grid_trace)
    assert not good.warning and not good.corrupt and not good.bad_chunk and not good.truncated


# -- 6: pair like with like ----------------------------------------------------------------------


def test_without_the_low_level_candidates_pair_with_the_recorded_planner_re_run_in_the_same_mode(point_trace):
    from replay import compare as C
    from replay import report as R
    from replay.rebuild import load

    rec = load(point_trace)
    rows = C.compare([rec], ["astar"], {"astar": []}, ("closed_loop",), progress=False)
    base = [r for r in rows if R.is_baseline(r)]
    assert base and all(r.sim == "abstraction" for r in base)  # the recorded D*, re-run, not its real-env record
    steps = [p for p in R.paired(rows) if p["metric"] == "steps"]
    assert len(steps) == 1 and steps[0]["sim"] == "abstraction"
    astar = {r.goal_index: r.steps for r in rows if r.planner == "astar"}
    dstar = {r.goal_index: r.steps for r in base}
    assert steps[0]["difference"] == pytest.approx(sum(astar[g] - dstar[g] for g in dstar) / len(dstar))
    line = R.format_paired(rows)[0]
    assert "astar vs dstar re-run (closed loop in the maze's symbolic abstraction" in line


def test_other_candidates_follow_the_recorded_subgoal_rule(tmp_path):
    from ink.planners.subgoals import LineOfSight
    from replay.rebuild import load, make_planner_for

    path = tmp_path / "los.mcap"
    record(compose(["planner=dstar", *POINT, "planner.subgoals=line_of_sight", "planner.clearance=0.2"]), path)
    rec = load(path)
    start, goal = tuple(rec.world.start), tuple(rec.world.goal)
    astar = make_planner_for(rec, "astar", [], start, goal)
    assert isinstance(astar, LineOfSight) and astar.clearance == 0.2  # before: the cell rule, conf/'s clearance
    assert not isinstance(make_planner_for(rec, "astar", ["planner.subgoals=cell"], start, goal), LineOfSight)


def test_the_setting_column_is_shown_whole_and_goals_without_a_decision_are_counted():
    from replay.compare import Row
    from replay import report as R

    opts = {"env.layout": "four_rooms_large_variant"}
    rows = [Row("t", "w", g, "dstar", "recorded", outcome="reached", steps=3, env="grid", recorded_planner="dstar",
                options=opts) for g in (0, 1)]
    rows.append(Row("t", "w", 0, "astar", "open_loop", decisions=3, agreed=3, agreement=1.0, env="grid",
                    recorded_planner="dstar", options=opts))
    assert "env.layout=four_rooms_large_variant" in R.format_table(rows)
    gaps = R.open_loop_gaps(rows)
    assert len(gaps) == 1 and "1 of 2 goals had no decision" in gaps[0] and "goal 1" in gaps[0]


# -- 7: compare's view of a multirun; rrd=true in a sweep -------------------------------------------


def test_compare_view_names_each_multirun_trace_apart_and_save_alone_writes_it(tmp_path):
    from replay.rebuild import trace_names

    assert trace_names(["/s/0/trace.mcap", "/s/1/trace.mcap"]) == ["0_trace", "1_trace"]
    res = cli("ink.run", "-m", "planner=dstar", "seed=0,1", "env.world=v:4:2", f"logs_dir={tmp_path}", "rrd=true")
    assert res.returncode == 0, res.stderr[-2000:]
    assert len(list(tmp_path.glob("multirun/*/*/*/trace.rrd"))) == 2  # before: only logs/run.rrd, the last job's
    assert (tmp_path / "run.rrd").is_file()
    sweep = next(p for p in (tmp_path / "multirun").glob("*/*") if p.is_dir())
    out = tmp_path / "views" / "cmp.rrd"  # a missing directory is made
    res = cli("replay", "compare", str(sweep), "--planners", "astar", "--modes", "closed_loop", "--save", str(out))
    assert res.returncode == 0 and out.is_file(), res.stderr[-2000:]  # before: --save without --view did nothing


# -- 8, 18: cut traces -----------------------------------------------------------------------------


def _killed_trace(tmp_path: Path) -> Path:
    proc = subprocess.Popen([sys.executable, "-m", "ink.run", "env=pointenv", "env.layout=hard", "goals=100000",
                             "lowlevel=scripted", f"logs_dir={tmp_path}"], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and not list(tmp_path.glob("runs/*/*/trace.mcap")):
        time.sleep(0.1)
    trace = next(iter(tmp_path.glob("runs/*/*/trace.mcap")))
    while time.time() < deadline and trace.stat().st_size < 60_000:
        time.sleep(0.1)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    return trace


def test_reproduce_of_a_killed_trace_compares_what_it_holds(tmp_path):
    trace = _killed_trace(tmp_path)
    held = read_trace(trace)
    assert held.truncated and "was the run killed?" in held.warning  # before: "damaged (RecordLengthLimitExceeded"
    res = cli("replay", "reproduce", str(trace))
    assert res.returncode == 0, res.stdout + res.stderr[-2000:]  # before: exit 1, and the whole 100000-goal run
    assert "the trace is cut" in res.stdout and "identical to the re-run's first" in res.stdout
    recorded, rerun = (int(w) for w in res.stdout.split(":")[1].split() if w.isdigit())
    assert recorded == len(held.records) and recorded <= rerun < recorded + 5_000  # up to the end of the cut goal


def test_compare_and_reproduce_on_a_trace_cut_before_its_first_goal_say_so(point_trace, tmp_path, chunk_spans):
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(point_trace.read_bytes()[: chunk_spans(point_trace)[0][1] + 10])  # only /world left
    assert [r.channel for r in read_trace(cut).records] == ["/world"]
    res = cli("replay", "compare", str(cut), "--planners", "astar")
    assert "is truncated" in res.stderr and "holds no goal" in res.stderr, res.stderr  # before: an empty table, no word
    rep = cli("replay", "reproduce", str(cut))  # nothing comparable is not "identical" (issue 45)
    one_line_exit_2(rep, "is truncated", "before its first goal: it holds nothing to reproduce")


# -- 9: trace_name ---------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["result.json", "exit.json", ".", "..", ".hydra", "mytrace", ".mcap", "a/b.mcap"])
def test_a_trace_name_that_is_not_an_mcap_file_name_is_refused(name):
    problem = config_error([f"trace_name={name}"])
    assert problem and problem.startswith("trace_name: must be a plain file name ending in .mcap")


def test_a_good_trace_name_is_what_compare_finds(tmp_path):
    res = cli("ink.run", "trace_name=mine.mcap", f"logs_dir={tmp_path}")
    assert res.returncode == 0, res.stderr
    run_dir = next(tmp_path.glob("runs/*/*"))
    assert (run_dir / "mine.mcap").is_file() and json.loads((run_dir / "result.json").read_text())["outcome"] == "reached"
    assert cli("replay", "compare", str(run_dir), "--modes", "open_loop").returncode == 0


# -- 10: a full disk -----------------------------------------------------------------------------


class _FullDisk:
    """A Foxglove writer whose disk fills after ``room`` flushes; as the real one after ENOSPC, it
    then refuses every later write, its close included."""

    def __init__(self, real, room: int) -> None:
        self.real, self.room, self.failed = real, room, False

    def flush(self) -> None:
        if self.room <= 0 or self.failed:
            self.failed = True
            raise RuntimeError("FoxgloveError: MCAP error: I/O error from writing, or reading a compression stream")
        self.room -= 1
        self.real.flush()

    def close(self) -> None:
        if self.failed:
            raise RuntimeError("FoxgloveError: MCAP error: attempted another write after a write method failed")
        self.real.close()

    def __getattr__(self, name):
        return getattr(self.real, name)


def test_a_write_that_fails_stops_the_run_at_the_next_message(tmp_path):
    from ink.trace.messages import KnowledgeUpdate

    w = TraceWriter(tmp_path / "t.mcap", flush_seconds=0.05)
    w._writer = _FullDisk(w._writer, room=1)
    w.emit(KnowledgeUpdate(0, [0, 0], "free"))
    w.write_metadata("a", {"b": 1})  # its flush is the one allowed
    w.emit(KnowledgeUpdate(1, [0, 1], "free"))
    deadline = time.time() + 30
    while w.failure is None and time.time() < deadline:  # the flusher's write fails
        time.sleep(0.02)
    with pytest.raises(TraceWriteError):
        w.emit(KnowledgeUpdate(2, [0, 2], "free"))
    w.close()  # no exception: what reached the file stays readable
    assert [r.message.step for r in read_trace(tmp_path / "t.mcap").records] == [0]


def _tmpfs(path: Path, size: str) -> bool:
    path.mkdir()
    return subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)],
                          capture_output=True).returncode == 0


def test_a_full_disk_stops_the_run_with_one_line_and_a_readable_trace(tmp_path):
    disk = tmp_path / "disk"
    if not _tmpfs(disk, "300k"):
        pytest.skip("no tmpfs mount here (not root); the failing-writer test above covers the writer")
    try:
        res = cli("ink.run", "env=pointenv", "env.layout=hard", "goals=100000", "lowlevel=scripted",
                  f"logs_dir={disk}", timeout=120)
        assert res.returncode == O.EXIT_TRACE, res.stderr[-2000:]
        assert len(res.stderr) < 2000 and "Traceback" not in res.stderr, res.stderr[-2000:]  # before: 371 MB in 120 s
        first = res.stderr.splitlines()[0]
        assert first.startswith("error: disk full writing ") and "the trace holds the run up to step" in first
        step = int(first.rsplit("step ", 1)[1])
        trace = read_trace(next(disk.glob("runs/*/*/trace.mcap")))
        assert trace.records and max(r.message.step for r in trace.records) == step
        assert not list(disk.glob(".*.tmp"))  # before: a 0-byte .run.mcap.PID.tmp
        full = cli("ink.run", f"logs_dir={disk}")  # starting on the full disk: one line
        assert full.returncode == O.EXIT_TRACE and full.stderr.count("\n") == 1 and "disk full" in full.stderr
    finally:
        subprocess.run(["umount", str(disk)], capture_output=True)


# -- 11: training's settings check: tests/test_recorder.py (the algorithm beside the other settings, one training) --


# -- 12, 13, 16: bad output paths, no display, bench and train inputs: one line before any work -------


def test_outputs_are_checked_before_any_work(grid_trace, tmp_path):
    (tmp_path / "adir").mkdir()
    ro = tmp_path / "ro.json"
    ro.write_text("{}")
    ro.chmod(0o444)
    for flag, path in (("--out", tmp_path / "adir"), ("--plot", "/proc/nope/p.png")):
        res = cli("replay", "compare", str(grid_trace), "--planners", "astar", flag, str(path))
        one_line_exit_2(res, flag)
        assert res.stdout == ""
    made = tmp_path / "new" / "rows.json"
    assert cli("replay", "compare", str(grid_trace), "--planners", "astar", "--out", str(made)).returncode == 0
    assert json.loads(made.read_text())
    one_line_exit_2(cli("replay", "view", str(grid_trace), "--save", "/proc/nope/v.rrd"), "--save")
    one_line_exit_2(cli("ink.bench", "symbolic", "--traces", "/proc/nope/t"), "--traces")


def test_view_without_a_display_says_to_save(grid_trace):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    res = cli("replay", "view", str(grid_trace), env=env, timeout=60)
    one_line_exit_2(res, "--save out.rrd")


@pytest.mark.parametrize("args,needle", [
    (["ink.bench", "symbolic", "--planner", "sorb"], "'sorb' is not a map planner"),
    (["ink.bench", "continuous", "--planner", "nope"], "'nope' is not a planner; choose from"),
    (["ink.bench", "symbolic", "--goal", "3", "3", "--worlds", "h"], "--goal 3 3: a wall in"),
    (["ink.bench", "antmaze", "--classes"], "nothing to run"),
    (["ink.bench", "continuous", "--start", "10", "10"], "--start without --goal"),
    (["ink.train", "train.init_from=nope", "train.algo=ppo"], "train.init_from=nope: no checkpoint"),
    (["ink.train", "logs_dir=/proc/nope"], "logs_dir=/proc/nope: cannot write there"),
    (["ink.run", "logs_dir=/proc/nope"], "logs_dir=/proc/nope: cannot write there"),
])
def test_bench_train_and_run_inputs_are_one_line_errors(args, needle):
    res = cli(*args, timeout=120)
    one_line_exit_2(res, needle)
    assert len(res.stderr.strip().splitlines()) <= 2


def test_the_continuous_bench_takes_the_planners_with_their_own_loop():
    """SoRB and fullgraph have their own loop (no map planning), yet are the continuous bench's
    baselines: its --planner takes them, where the symbolic bench's refuses SoRB."""
    import argparse

    from ink.bench import continuous

    ap = argparse.ArgumentParser()
    continuous.add_arguments(ap)
    assert ap.parse_args(["--planner", "dstar", "sorb", "fullgraph"]).planner == ["dstar", "sorb", "fullgraph"]


# -- 14, 15: planners at the minimum of every numeric option; every value checked by its schema -------


def _minimum(schema: str, name: str, value):
    """The smallest value the schema accepts for a numeric option (0, 1 or a small positive float)."""
    from ink.config import ConfigError, planner_conf

    kind = type(value)
    for v in ((0, 1, 2) if kind is int else (0.0, 1e-6)):
        try:
            planner_conf(schema, **{name: v})
            return v
        except ConfigError:
            continue
    raise AssertionError(f"no small value of {name} is accepted")


@pytest.mark.parametrize("planner", ["astar", "dstar", "bwts", "bamcp", "exact", "fullgraph"])
def test_every_planner_runs_at_the_minimum_of_each_numeric_option(planner):
    import dataclasses

    from ink.build import build
    from ink.config import planner_conf
    from ink.loop.agent import discard
    from ink.planners.exact import BudgetExceeded
    from ink.record import execute

    conf = planner_conf(planner, **({"belief": "h"} if planner == "exact" else {}))
    numeric = [f.name for f in dataclasses.fields(conf) if type(getattr(conf, f.name)) in (int, float)
               and not isinstance(getattr(conf, f.name), bool)]
    assert numeric or planner in ("astar", "dstar", "fullgraph")
    for name in numeric:
        low = _minimum(planner, name, getattr(conf, name))
        overrides = [f"planner={planner}", "env.world=h:3:5", "step_cap=30", f"planner.{name}={low}"]
        if planner == "exact":
            overrides.append("planner.belief=h")
        try:  # before: bamcp simulations=1 raised ValueError
            results = execute(build(compose(overrides)), discard)
        except BudgetExceeded:  # the exact solver at a budget of 1 node or 1 microsecond: its documented user error
            assert planner == "exact" and name in ("node_budget", "seconds_budget")
            continue
        assert results and results[-1].outcome in O.OUTCOMES, (name, low)


@pytest.mark.parametrize("key,value,needle", [("rollout_targets", "[nowhere]", "unknown 'nowhere'"),
                                              ("rollout_sweeps", "[diag]", "unknown 'diag'")])
def test_rollout_names_are_checked_by_the_schema(key, value, needle):
    problem = config_error(["planner=bwts", f"planner.{key}={value}"])
    assert problem and problem.startswith(f"planner.{key}: {needle}")


# -- 19, 20: the reasons, said where the user looks ---------------------------------------------------


def test_a_goal_without_a_path_prints_the_recorded_reason(tmp_path):
    res = cli("ink.run", "planner=bwts", "planner.belief=gr_mazes", f"logs_dir={tmp_path}")
    assert res.returncode == 3
    assert "goal 0: no_path: " in res.stderr and "belief set" in res.stderr, res.stderr[-2000:]


def test_the_before_the_run_line_claims_nothing_about_logs_run_mcap():
    from ink.run import _not_begun

    assert "run.mcap" not in _not_begun(signal.SIGINT) and "no trace written" in _not_begun(signal.SIGINT)


def test_one_trace_less_directory_in_a_glob_is_skipped_with_a_warning(grid_trace, tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    (tmp_path / "a" / "t.mcap").write_bytes(grid_trace.read_bytes())
    res = cli("replay", "compare", str(tmp_path / "*"), "--planners", "astar", "--modes", "open_loop")
    assert res.returncode == 0, res.stderr[-2000:]
    assert "b: no trace files in this directory; skipped" in res.stderr
