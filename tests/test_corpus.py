"""Replay at corpus scale: compare, reproduce and summary over many traces, spread over processes
(``--jobs``) or a Hydra launcher's jobs (``--launcher``), give the same results as one process; the
rows of shards compared apart merge (``replay report``) into the report of one compare over all."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from ink.compose import compose
from ink.record import record

ROOT = Path(__file__).resolve().parent.parent

#: a small sweep: two planners, seeds, a second goal, one continuous run (its closed loop runs on the
#: maze's abstraction), and a setting (goals) that is constant within each half but not across them
RUNS = [["planner=dstar", "env.world=h:3:5", "seed=0"], ["planner=dstar", "env.world=h:3:5", "seed=1"],
        ["planner=bwts", "env.world=v:6:1", "seed=2"], ["planner=dstar", "env=pointenv", "env.layout=u", "lowlevel=scripted"],
        ["planner=dstar", "env.world=h:3:5", "seed=3", "goals=2"], ["planner=bwts", "env.world=h:5:8", "seed=4", "goals=2"],
        ["planner=dstar", "env.world=v:4:2", "seed=5", "goals=2"], ["planner=astar", "env.world=h:3:5", "seed=6", "goals=2"]]


def cli(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "replay", *args], cwd=ROOT, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def corpus(tmp_path_factory) -> Path:
    """A multirun-like directory: ``N/trace.mcap`` per run."""
    root = tmp_path_factory.mktemp("corpus")
    for i, overrides in enumerate(RUNS):
        (root / str(i)).mkdir()
        record(compose(overrides), root / str(i) / "trace.mcap")
    return root


def rows_of(path: Path) -> list[dict]:
    """--out rows, less the one wall-clock field (planning seconds per decision)."""
    rows = json.loads(path.read_text())
    for r in rows:
        r.pop("seconds_per_decision")
    return rows


def without_seconds(text: str) -> str:
    """A report less its wall-clock column (s/decision: 0.00123) and progress bars."""
    return re.sub(r"\s\d+\.\d{5}\s", " S ", "\n".join(ln for ln in text.splitlines() if "trace/s" not in ln))


def test_compare_on_two_processes_gives_the_serial_rows_table_and_paired_intervals(corpus, tmp_path):
    serial = cli("compare", str(corpus), "--planners", "dstar", "bwts", "--out", str(tmp_path / "one.json"))
    assert serial.returncode == 0, serial.stderr[-2000:]
    two = cli("compare", str(corpus), "--planners", "dstar", "bwts", "--out", str(tmp_path / "two.json"), "--jobs", "2")
    assert two.returncode == 0, two.stderr[-2000:]
    one_rows, two_rows = rows_of(tmp_path / "one.json"), rows_of(tmp_path / "two.json")
    assert len(one_rows) > 60 and one_rows == two_rows, "the same rows, in the same order"
    assert {r["trace"] for r in one_rows} == {str(corpus / str(i) / "trace.mcap") for i in range(len(RUNS))}
    assert "95% bootstrap intervals" in serial.stdout  # the paired lines: the same seeded intervals
    assert without_seconds(serial.stdout.replace("one.json", "X")) == without_seconds(two.stdout.replace("two.json", "X"))


def test_compare_through_the_joblib_launcher_gives_the_serial_rows(corpus, tmp_path):
    serial = cli("compare", str(corpus), "--planners", "dstar", "--modes", "closed_loop", "--out", str(tmp_path / "one.json"))
    assert serial.returncode == 0, serial.stderr[-2000:]
    work = tmp_path / "work"
    res = cli("compare", str(corpus), "--planners", "dstar", "--modes", "closed_loop", "--out", str(tmp_path / "l.json"),
              "--launcher", "joblib", "--launcher-set", "hydra.launcher.n_jobs=2", "--shard-size", "3",
              "--work-dir", str(work))
    assert res.returncode == 0, res.stderr[-3000:]
    assert rows_of(tmp_path / "l.json") == rows_of(tmp_path / "one.json")
    assert sorted(p.name for p in work.glob("shard-*.json")) == ["shard-0.json", "shard-1.json", "shard-2.json"]  # 8 traces, 3 a job
    assert "through hydra/launcher=joblib" in res.stderr and "replay.shards" in res.stderr


def test_shards_compared_apart_merge_into_the_report_of_one_compare(corpus, tmp_path):
    """The first half has goals=1 and the second goals=2: within each half goals does not vary, so
    each shard's rows lack it; merged, the report splits the groups by it as one compare does."""
    every = [str(corpus / str(i) / "trace.mcap") for i in range(len(RUNS))]
    whole = cli("compare", *every, "--planners", "dstar", "bwts", "--out", str(tmp_path / "all.json"), "--plot", str(tmp_path / "w.png"))
    a = cli("compare", *every[:4], "--planners", "dstar", "bwts", "--out", str(tmp_path / "a.json"))
    b = cli("compare", *every[4:], "--planners", "dstar", "bwts", "--out", str(tmp_path / "b.json"))
    assert whole.returncode == a.returncode == b.returncode == 0, whole.stderr[-2000:]
    assert all("goals" not in r["options"] for r in json.loads((tmp_path / "a.json").read_text()))
    merged = cli("report", str(tmp_path / "a.json"), str(tmp_path / "b.json"), "--out", str(tmp_path / "m.json"),
                 "--plot", str(tmp_path / "m.png"))
    assert merged.returncode == 0, merged.stderr[-2000:]
    assert (tmp_path / "m.png").stat().st_size > 10_000
    assert rows_of(tmp_path / "m.json") == [{**r} for r in rows_of(tmp_path / "all.json")]
    # the same table (its setting column has goals=1 / goals=2), paired lines and divergences, run times aside
    strip = lambda out: without_seconds(re.sub(r"wrote \S+", "wrote X", out))  # noqa: E731
    assert strip(merged.stdout) == strip(whole.stdout)
    assert "goals=2" in whole.stdout
    # what is not a rows file: one line, exit 2
    (tmp_path / "bad.json").write_text('{"rows": 1}')
    bad = cli("report", str(tmp_path / "bad.json"))
    assert bad.returncode == 2 and "not the rows of `python -m replay compare --out`" in bad.stderr
    assert "Traceback" not in bad.stderr


def test_reproduce_over_a_directory_names_each_divergent_trace_and_counts(corpus, tmp_path):
    from ink.trace import TraceWriter, read_trace

    copy = tmp_path / "sweep"
    for i in (0, 2, 3):
        (copy / str(i)).mkdir(parents=True)
        (copy / str(i) / "trace.mcap").write_bytes((corpus / str(i) / "trace.mcap").read_bytes())
    trace = read_trace(corpus / "1" / "trace.mcap")
    (copy / "1").mkdir()
    first = next(r.seq for r in trace.records if r.channel == "/subgoal")
    with TraceWriter(copy / "1" / "trace.mcap", trace.metadata) as w:  # one trace tampered: its first subgoal moved
        for r in trace.records:
            m = r.message
            if r.seq == first:
                m = type(m)(**{**{f: getattr(m, f) for f in m.__struct_fields__}, "cell": [9, 9]})
            w.emit(m)
    for jobs in ("1", "2"):
        res = cli("reproduce", str(copy), "--jobs", jobs)
        assert res.returncode == 1, (jobs, res.stdout, res.stderr[-2000:])
        lines = res.stdout.splitlines()
        assert lines[-1] == f"reproduce: 4 traces: 3 identical, 1 diverged: {copy / '1' / 'trace.mcap'}", lines
        diverged = [ln for ln in lines if ln.startswith("diverged:")]
        assert len(diverged) == 1 and "first divergence at message" in diverged[0] and "field cell[0]: recorded 9" in diverged[0]
    ok = cli("reproduce", str(copy / "0"), str(copy / "2" / "trace.mcap"))
    assert ok.returncode == 0 and ok.stdout.splitlines()[-1] == "reproduce: 2 traces: 2 identical, 0 diverged"
    many_out = cli("reproduce", str(copy), "--trace-out", str(tmp_path / "x.mcap"))
    assert many_out.returncode == 2 and "--trace-out: one trace only (4 given)" in many_out.stderr


def test_the_summary_of_a_sweep_directory_is_a_line_per_trace_and_totals(corpus):
    res = cli("summary", str(corpus), "--jobs", "2")
    assert res.returncode == 0, res.stderr[-2000:]
    lines = res.stdout.splitlines()
    body = [ln for ln in lines if re.match(r"\d+_trace ", ln)]
    assert len(body) == len(RUNS)
    assert body[2].split()[1:5] == ["grid", "v:6:1", "bwts", "2"]  # env, layout, planner, seed
    assert body[3].split()[1:4] == ["pointenv", "u", "dstar"]
    from ink.trace import read_trace

    goals = reached = samples = 0
    for i in range(len(RUNS)):  # the totals against the traces' own /episode records
        ends = [m for m in read_trace(corpus / str(i) / "trace.mcap").on("/episode") if m.outcome != "running"]
        goals, reached, samples = goals + len(ends), reached + sum(m.outcome == "reached" for m in ends), samples + sum(m.samples for m in ends)
    assert f"{len(RUNS)} traces (0 unreadable, 0 cut or corrupt): {reached} of {goals} goals reached" in res.stdout
    assert f" {samples} samples ({samples / goals:.1f} per finished goal)" in res.stdout  # every goal here finished
    group = [i for i, r in enumerate(RUNS) if r[:2] == ["planner=dstar", "env.world=h:3:5"]]  # runs 0, 1, 4
    ends = [m for i in group for m in read_trace(corpus / str(i) / "trace.mcap").on("/episode") if m.outcome != "running"]
    per = sum(m.samples for m in ends) / len(ends)  # per goal, not per trace: run 4 has two goals
    assert len(ends) == len(group) + 1
    assert f"  grid h:3:5 dstar: {len(group)} traces, {len(ends)} of {len(ends)} goals reached, {per:.1f} samples per finished goal" in res.stdout
    assert cli(str(corpus)).stdout == res.stdout  # `python -m replay DIR` is the same summary


@pytest.mark.parametrize("args,needle", [
    (["compare", "--jobs", "0"], "--jobs: must be at least 1, got 0"),
    (["reproduce", "--jobs", "2", "--launcher", "joblib"], "--jobs and --launcher: give one"),
    (["summary", "--launcher", "nosuch"], "hydra/launcher"),
    (["compare", "--shard-size", "0", "--launcher", "joblib"], "--shard-size: must be at least 1"),
])
def test_bad_spread_options_are_one_line_before_any_work(corpus, args, needle):
    res = cli(args[0], str(corpus), *args[1:])
    assert res.returncode == 2 and needle in res.stderr, res.stderr[-2000:]
    assert "Traceback" not in res.stderr and len(res.stderr.strip().splitlines()) == 1


def test_a_trace_a_worker_cannot_read_is_named_and_the_others_stand(corpus, tmp_path):
    """A trace whose head is sound but whose messages are not: found by the worker, not before."""
    from ink.trace import TraceWriter, read_trace

    mixed = tmp_path / "mixed"
    (mixed / "0").mkdir(parents=True)
    (mixed / "0" / "trace.mcap").write_bytes((corpus / "0" / "trace.mcap").read_bytes())
    t = read_trace(corpus / "2" / "trace.mcap")
    (mixed / "1").mkdir()
    with TraceWriter(mixed / "1" / "trace.mcap", t.metadata) as w:  # an /episode end with no start: malformed
        for r in t.records:
            if r.channel != "/episode" or r.message.outcome != "running":
                w.emit(r.message)
    res = cli("compare", str(mixed), "--planners", "dstar", "--jobs", "2", "--out", str(tmp_path / "r.json"))
    assert res.returncode == 1, res.stderr[-2000:]
    assert any(ln.startswith("error: ") and "mixed/1/trace.mcap" in ln and "malformed" in ln for ln in res.stderr.splitlines())
    assert {r["trace"] for r in json.loads((tmp_path / "r.json").read_text())} == {str(mixed / "0" / "trace.mcap")}


def _tagged(tag: str) -> list[int]:
    """The live processes whose environment carries ``tag`` (a run's workers and forkserver inherit it)."""
    out = []
    for proc in Path("/proc").iterdir():
        try:
            if proc.name.isdigit() and tag.encode() in (proc / "environ").read_bytes():
                if (proc / "stat").read_text().rsplit(")", 1)[1].split()[0] != "Z":
                    out.append(int(proc.name))
        except OSError:
            continue
    return out


@pytest.mark.skipif(not Path("/proc/self/environ").exists(), reason="reads /proc")
@pytest.mark.parametrize("sig,code", [("SIGTERM", 143), ("SIGKILL", -9)])
def test_a_compare_on_workers_stopped_by_a_signal_leaves_no_process_behind(corpus, sig, code):
    """SIGTERM: one line, exit 143, the pool stopped; SIGKILL of the parent: its workers (children
    of the forkserver, not of it) notice and end. Either way nothing is left waiting for work."""
    import os
    import signal
    import time
    import uuid

    tag = f"INK_TEST_TAG={uuid.uuid4().hex}"
    env = {**os.environ, tag.split("=")[0]: tag.split("=")[1]}
    p = subprocess.Popen([sys.executable, "-m", "replay", "compare", str(corpus), "--planners", "bwts", "--jobs", "2",
                          "--set", "bwts.iterations=200000"], cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    # the parent, multiprocessing's resource tracker and forkserver, and the two workers: all started
    while len(_tagged(tag)) < 5 and time.monotonic() < deadline:
        time.sleep(0.2)
    assert len(_tagged(tag)) >= 5, "the workers did not start"
    time.sleep(1.0)  # past the pool's start-up (a signal inside it has a starting worker print the stdlib's traceback)
    p.send_signal(getattr(signal, sig))
    err = p.communicate(timeout=120)[1]
    assert p.returncode == code, err[-2000:]
    if sig == "SIGTERM":
        assert "interrupted by SIGTERM: the traces are unchanged" in err and "Traceback" not in err
        assert "leaked" not in err, err[-2000:]  # the parent ended cleanly, not killed on the way out
    deadline = time.monotonic() + 60
    while _tagged(tag) and time.monotonic() < deadline:
        time.sleep(0.5)
    assert _tagged(tag) == [], "processes of the stopped compare are still running"


def test_the_default_shard_size_is_a_32nd_of_the_corpus_rounded_up_and_the_missing_jobs_line():
    """shard_size against its definition (math.ceil); the line for jobs that wrote nothing names the
    first ten and says "..." only when there are more (mutation survivors of replay/shards.py)."""
    import math

    from replay.shards import MIN_SHARDS, SHARD_SIZE, no_results, shard_size

    for n in (1, 31, 32, 33, 64, 65, 1000, 3199, 3200, 3201, 10**6):
        assert shard_size(n) == max(1, min(SHARD_SIZE, math.ceil(n / MIN_SHARDS))), n
    logs = Path("/x/multirun")
    assert no_results(list(range(10)), 1, logs) == ("the launcher's jobs 0, 1, 2, 3, 4, 5, 6, 7, 8, 9 wrote no results "
                                                   "(exit 1; their logs: /x/multirun)")
    assert no_results(list(range(11)), 2, logs).startswith("the launcher's jobs 0, 1, 2, 3, 4, 5, 6, 7, 8, 9 ... wrote")
    assert no_results([3], 0, logs).startswith("the launcher's jobs 3 wrote")


def test_launcher_jobs_that_wrote_no_results_are_one_line_naming_them_and_their_logs(tmp_path, monkeypatch, capsys):
    """The launcher (stood in for: it writes shard 0's results and exits 3) left shard 1 without
    results: a ConfigError naming job 1, the launcher's exit status and the multirun directory."""
    import subprocess as sp

    from ink.config import ConfigError
    from replay.shards import Spread, each

    work = tmp_path / "work"

    def launcher(cmd, **_kw):
        (work / "shard-0.json").write_text("[]")
        return sp.CompletedProcess(cmd, 3)

    monkeypatch.setattr(sp, "run", launcher)
    spread = Spread(launcher="joblib", shard_size=1, work_dir=work, progress=False)
    with pytest.raises(ConfigError) as err:
        list(each("compare", [{"path": "a"}, {"path": "b"}], {}, spread, "compare"))
    assert str(err.value) == f"the launcher's jobs 1 wrote no results (exit 3; their logs: {work.resolve() / 'multirun'})"


def test_a_launcher_without_a_work_dir_writes_under_logs_replay_one_directory_a_command():
    import os

    from replay.shards import default_work_dir

    where = default_work_dir()
    assert where.parent == Path("logs") / "replay" and where.name.endswith(f"-{os.getpid()}")
    assert re.fullmatch(r"\d{4}-\d\d-\d\d_\d\d-\d\d-\d\d-\d+", where.name)


def test_local_processes_run_every_item_beyond_the_first_in_flight_and_keep_their_order():
    """``each`` on processes keeps at most 4 x jobs items in flight and submits one more as each
    comes back: with 2 jobs, 20 items are 12 beyond the first 8 (a mutant that stopped submitting
    after the first lost them silently). ``json:dumps`` is the task: its results are known."""
    from replay.shards import Spread, each

    items = [{"i": k, "pad": "x" * (k % 3)} for k in range(20)]
    got = list(each("json:dumps", items, {}, Spread(jobs=2, progress=False), "test"))
    assert got == [json.dumps(item) for item in items]
