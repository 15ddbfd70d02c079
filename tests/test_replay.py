"""Replay: offline re-evaluation, the rerun view and reproduction, on traces written by ``ink.run``."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from ink.compose import compose
from ink.record import record
from replay import compare as C
from replay.rebuild import load

ROOT = Path(__file__).resolve().parent.parent


def rerun_cli() -> str:
    """The rerun CLI of this environment (beside its python, also when the venv is not activated)."""
    here = Path(sys.executable).parent / "rerun"
    found = str(here) if here.is_file() else shutil.which("rerun")
    assert found, "the rerun CLI ships with rerun-sdk"
    return found


def recorded(tmp_path: Path, *overrides: str) -> Path:
    path = tmp_path / f"{abs(hash(overrides))}.mcap"
    record(compose(list(overrides)), path)
    return path


@pytest.mark.parametrize("overrides", [
    ("planner=dstar", "env.world=h:3:5"),
    ("planner=astar", "env.world=v:6:1"),
    ("planner=bwts", "planner.belief=hv", "env.world=v:4:2", "seed=3"),
    ("planner=bwts", "env.world=h:5:8", "planner.iterations=300", "seed=1"),  # InK-BWTS, generated belief sets
    ("planner=dstar", "env=pointenv", "env.layout=medium", "goals=3", "lowlevel=scripted"),
])
def test_the_recorded_planner_refed_its_own_trace_agrees_on_every_decision(tmp_path, overrides):
    rec = load(recorded(tmp_path, *overrides))
    rows = C.open_loop(rec, rec.planner_name, [])
    assert rows and all(r.agreement == 1.0 and r.first_divergence is None for r in rows)
    assert sum(r.decisions for r in rows) == len(rec.trace.on("/subgoal"))


def test_another_planner_diverges_where_its_choice_differs(tmp_path):
    rec = load(recorded(tmp_path, "planner=dstar", "planner.tie=URDL", "env.world=h:3:5"))
    (row,) = C.open_loop(rec, "dstar", ["planner.tie=RULD"])  # right-first ties: the first move differs
    assert row.agreement < 1.0 and row.first_divergence["index"] == 0
    assert row.first_divergence["recorded"] == [0, 1] and row.first_divergence["candidate"] == [1, 0]


def test_closed_loop_dstar_reproduces_the_recorded_steps_exactly(tmp_path):
    for world in ("h:3:5", "v:7:0", "h:8:9"):
        rec = load(recorded(tmp_path, "planner=dstar", f"env.world={world}"))
        (closed,) = C.closed_loop(rec, "dstar", [])
        (rec_row,) = C.recorded_rows(rec)
        assert (closed.steps, closed.bumps, closed.outcome) == (rec_row.steps, rec_row.bumps, "reached")


def test_closed_loop_on_a_prior_trace_reports_the_optimum_as_floor(tmp_path):
    rec = load(recorded(tmp_path, "planner=bwts", "planner.belief=h", "env.world=h:4:6"))
    rows = C.closed_loop(rec, "exact", []) + C.closed_loop(rec, "bwts", [])
    assert all(r.cstar == pytest.approx(22.5) for r in rows)  # C* of W_h (the closed form)
    assert all(r.outcome == "reached" for r in rows)


def test_closed_loop_on_a_continuous_trace_uses_the_maze_abstraction_or_the_low_level(tmp_path):
    rec = load(recorded(tmp_path, "planner=dstar", "env=pointenv", "env.layout=four_rooms", "lowlevel=scripted"))
    (sym,) = C.closed_loop(rec, "dstar", [])
    (real,) = C.closed_loop(rec, "dstar", [], lowlevel=True)
    (rec_row,) = C.recorded_rows(rec)
    assert sym.outcome == real.outcome == "reached" and sym.samples is None
    assert real.samples == rec_row.samples and real.steps == rec_row.steps, "same env, seed and low level"


def test_compare_cli_over_a_multirun_directory(tmp_path):
    res = subprocess.run([sys.executable, "-m", "ink.run", "-m", "planner=dstar,astar", "env.world=h:3:5,v:5:5",
                          f"logs_dir={tmp_path}"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    out, png = tmp_path / "rows.json", tmp_path / "cmp.png"
    res = subprocess.run([sys.executable, "-m", "replay", "compare", str(tmp_path / "multirun"), "--planners", "dstar",
                          "astar", "--out", str(out), "--plot", str(png)], cwd=ROOT, capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    rows = json.loads(out.read_text())
    assert {r["mode"] for r in rows} == {"recorded", "open_loop", "closed_loop"}
    assert len({r["trace"] for r in rows}) == 4 and png.stat().st_size > 10_000
    for r in rows:
        assert {"trace", "planner", "mode"} <= set(r)
        if r["mode"] == "open_loop":
            assert 0 <= r["agreement"] <= 1 and r["decisions"] > 0 and r["seconds_per_decision"] > 0
        else:
            assert r["outcome"] == "reached" and r["steps"] >= 18 and r["bumps"] is not None
    assert "h:3:5" in res.stdout and "v:5:5" in res.stdout


def test_view_saves_a_recording_that_rerun_verifies(tmp_path):
    trace = recorded(tmp_path, "planner=bwts", "env=pointenv", "env.layout=u", "lowlevel=scripted", "goals=2")
    rrd = tmp_path / "out.rrd"
    res = subprocess.run([sys.executable, "-m", "replay", "view", str(trace), "--save", str(rrd)], cwd=ROOT,
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    rerun = rerun_cli()
    verify = subprocess.run([rerun, "rrd", "verify", str(rrd)], capture_output=True, text=True, timeout=300)
    assert verify.returncode == 0, verify.stderr[-2000:]
    printed = subprocess.run([rerun, "rrd", "print", str(rrd)], capture_output=True, text=True, timeout=300).stdout
    for entity in ("/map/grid/maze", "/map/grid/knowledge", "/map/agent", "/map/trajectory", "/map/subgoal",
                   "/map/events", "/plots/samples", "/plots/planner/belief_size", "/log"):
        assert entity in printed, entity
    from replay.view import view

    view(str(recorded(tmp_path, "planner=dstar", "env=pointenv", "env.layout=u", "lowlevel=scripted")), save=str(rrd))
    printed = subprocess.run([rerun, "rrd", "print", str(rrd)], capture_output=True, text=True, timeout=300).stdout
    assert "/map/plan" in printed, "a path planner's plan is drawn"


def test_reproduce_gives_an_identical_stream(tmp_path):
    for overrides in (("planner=bwts", "env.world=v:5:3"), ("planner=dstar", "env=pointenv", "env.layout=hard", "goals=4")):
        report = __import__("replay.reproduce", fromlist=["reproduce"]).reproduce(recorded(tmp_path, *overrides))
        assert report.identical and report.old == report.new > 10, report.text()


def test_reproduce_reports_the_first_divergence(tmp_path):
    from ink.trace import TraceWriter, read_trace
    from replay.reproduce import reproduce

    path = recorded(tmp_path, "planner=dstar", "env.world=h:3:5")
    trace = read_trace(path)
    tampered = tmp_path / "tampered.mcap"
    with TraceWriter(tampered, trace.metadata) as w:
        for i, r in enumerate(trace.records):
            m = r.message
            if i == 6:
                m = type(m)(**{**{f: getattr(m, f) for f in m.__struct_fields__}, "cell": [9, 9]})
            w.emit(m)
    report = reproduce(tampered)
    assert not report.identical and report.first["index"] == 6 and report.first["recorded"]["cell"] == [9, 9]
    res = subprocess.run([sys.executable, "-m", "replay", "reproduce", str(tampered)], cwd=ROOT, capture_output=True,
                         text=True, timeout=120)
    assert res.returncode == 1 and "first divergence at message 6" in res.stdout
    # the report names the field that differs and both values, not two whole messages
    field = report.first["field"]
    assert field in ("cell[0]", "cell[1]") and report.first["recorded_value"] == 9
    assert f"field {field}:" in res.stdout and "recorded: 9" in res.stdout
    assert all(len(line) < 300 for line in res.stdout.splitlines())


def test_first_difference_names_the_path_and_both_values():
    from replay.reproduce import first_difference

    a = {"step": 3, "events": [{"kind": "bump", "cell": [1, 2]}], "states": [0.5, 1.0]}
    assert first_difference(a, json.loads(json.dumps(a))) is None
    assert first_difference(a, {**a, "events": [{"kind": "reached", "cell": [1, 2]}]}) == ("events[0].kind", "bump", "reached")
    assert first_difference(a, {**a, "states": [0.5, 1.0, 2.0]}) == ("states.length", 2, 3)
    assert first_difference(a, {**a, "states": [0.5, 1.5]}) == ("states[1]", 1.0, 1.5)
    assert first_difference(a, {**a, "step": 3.0}) == ("step", 3, 3.0)  # a type change is a difference
    assert first_difference({"x": 1}, {"x": 1, "y": 2}) == ("y", "(absent)", 2)


def with_versions(tmp_path: Path, trace: Path, **versions: str) -> Path:
    """A copy of a trace whose metadata records other package versions."""
    from ink.trace import TraceWriter, read_trace

    t = read_trace(trace)
    out = tmp_path / f"versions-{trace.name}"
    with TraceWriter(out, {**t.metadata, "versions": {**t.metadata["versions"], **versions}}) as w:
        for r in t.records:
            w.emit(r.message)
    return out


def test_reproduce_and_compare_print_each_package_whose_version_differs(tmp_path):
    from importlib.metadata import version

    trace = with_versions(tmp_path, recorded(tmp_path, "planner=dstar", "env.world=h:3:5"), numpy="1.0.0", mcap="0.1")
    res = subprocess.run([sys.executable, "-m", "replay", "reproduce", str(trace)], cwd=ROOT, capture_output=True,
                         text=True, timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr  # same behaviour, other versions
    lines = [ln.strip() for ln in res.stdout.splitlines() if "version differs" in ln]
    assert lines == [f"version differs: mcap recorded 0.1, now {version('mcap')}",
                     f"version differs: numpy recorded 1.0.0, now {version('numpy')}"]
    two = [trace, with_versions(tmp_path, recorded(tmp_path, "planner=astar", "env.world=h:3:5"), numpy="1.0.0")]
    res = subprocess.run([sys.executable, "-m", "replay", "compare", *map(str, two), "--planners", "dstar"], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    lines = [ln for ln in res.stderr.splitlines() if "version differs" in ln]
    assert lines == [f"version differs: mcap recorded 0.1 (1 of 2 traces), now {version('mcap')}",
                     f"version differs: numpy recorded 1.0.0 (2 of 2 traces), now {version('numpy')}"]


def test_compare_isolates_a_failing_candidate(tmp_path):
    # sorb plans over a replay buffer's states, not a knowledge map: it cannot be re-planned on a
    # trace; dstar's rows, the table and --out must still come, and the exit status says one failed
    trace = recorded(tmp_path, "planner=dstar", "env.world=h:3:5")
    out = tmp_path / "rows.json"
    res = subprocess.run([sys.executable, "-m", "replay", "compare", str(trace), "--planners", "sorb", "dstar",
                          "--out", str(out)], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode == 1 and "Traceback" not in res.stderr
    assert "2 of 4 candidate runs failed (sorb" in res.stderr
    rows = json.loads(out.read_text())
    failed = [r for r in rows if r["error"]]
    assert {(r["planner"], r["mode"]) for r in failed} == {("sorb", "open_loop"), ("sorb", "closed_loop")}
    assert all("planner=sorb does not plan on the knowledge map" in r["error"] and "\n" not in r["error"] for r in failed)
    dstar = [r for r in rows if r["planner"] == "dstar"]
    assert {r["mode"] for r in dstar} == {"recorded", "open_loop", "closed_loop"} and not any(r["error"] for r in dstar)
    table = res.stdout.splitlines()
    assert sum("FAILED" in ln and "sorb" in ln for ln in table) == 2
    assert any(ln.split()[1:3] == ["dstar", "closed_loop"] for ln in table)


def test_replay_on_bad_files_is_a_clear_error(tmp_path):
    from ink.trace.mcap_io import MAGIC

    bad = tmp_path / "bad.mcap"
    bad.write_bytes(MAGIC + b"\x00garbage" * 100)
    for cmd in (["summary", str(bad)], ["compare", str(bad)], ["view", str(bad), "--save", str(tmp_path / "x.rrd")]):
        res = subprocess.run([sys.executable, "-m", "replay", *cmd], cwd=ROOT, capture_output=True, text=True, timeout=120)
        assert res.returncode == 2 and "not a valid MCAP file" in res.stderr and "Traceback" not in res.stderr


def test_a_truncated_trace_is_summarised_with_a_warning(tmp_path):
    path = recorded(tmp_path, "planner=dstar", "env=pointenv", "env.layout=hard", "goals=30", "lowlevel=scripted")
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * 0.6)])
    res = subprocess.run([sys.executable, "-m", "replay", str(cut)], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and "truncated" in res.stderr and "recovered the" in res.stderr
    assert "episodes:" in res.stdout


def test_compare_view_saves_the_candidates_closed_loop_paths(tmp_path):
    trace = recorded(tmp_path, "planner=dstar", "env.world=h:3:5")
    rrd = tmp_path / "cmp.rrd"
    res = subprocess.run([sys.executable, "-m", "replay", "compare", str(trace), "--planners", "dstar", "astar",
                          "--modes", "closed_loop", "--view", "--save", str(rrd)], cwd=ROOT, capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    printed = subprocess.run([rerun_cli(), "rrd", "print", str(rrd)], capture_output=True, text=True,
                             timeout=300).stdout
    stem = trace.stem
    assert f"/map/{stem}/dstar/goal_0" in printed and f"/map/{stem}/astar/goal_0" in printed


def test_reproduce_uses_the_recorded_world_not_the_layout_file(tmp_path):
    # a trace is self-contained: after the run, its layout file changes (or goes); reproducing it
    # must rebuild the maze from the trace's /world record
    maze = tmp_path / "maze.txt"
    maze.write_text("......\n.####.\n......\n.#..#.\n......\n")
    trace = recorded(tmp_path, "env=pointenv", f"env.layout={maze}", "lowlevel=scripted", "goals=4", "env.goal=[5,4]")
    maze.write_text("......\n......\n......\n......\n......\n")  # no walls now
    from replay.reproduce import reproduce

    report = reproduce(trace)
    assert report.identical, report.text()
    maze.unlink()
    assert reproduce(trace).identical


def test_a_trace_with_options_this_ink_no_longer_has_replays_without_them(tmp_path):
    from ink.trace import TraceWriter, read_trace
    from replay.reproduce import reproduce

    trace = read_trace(recorded(tmp_path, "planner=dstar", "env.world=h:3:5"))
    yaml = trace.metadata["config"]["yaml"].replace("planner:\n", "planner:\n  retired_option: 3\n", 1)
    assert "retired_option" in yaml
    old = tmp_path / "old.mcap"
    with TraceWriter(old, {**trace.metadata, "config": {"yaml": yaml + "retired_top: true\n"}}) as w:
        for r in trace.records:
            w.emit(r.message)
    rec = load(old)
    assert rec.dropped == ["planner.retired_option", "retired_top"] and "retired_option" not in str(rec.config)
    report = reproduce(old)
    assert report.identical and any("planner.retired_option" in d for d in report.differences), report.text()
    res = subprocess.run([sys.executable, "-m", "replay", "compare", str(old), "--planners", "dstar"], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and "no longer has (planner.retired_option, retired_top)" in res.stderr, res.stderr
