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
from replay import report as R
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
    import time

    rec = load(recorded(tmp_path, *overrides))
    t0 = time.perf_counter()
    rows = C.open_loop(rec, rec.planner_name, [])
    took = time.perf_counter() - t0
    assert rows and all(r.agreement == 1.0 and r.first_divergence is None for r in rows)
    assert sum(r.decisions for r in rows) == len(rec.trace.on("/subgoal"))
    # the planning time it reports is the decisions' share of the wall time the call took
    assert 0 < sum(r.seconds_per_decision * r.decisions for r in rows) <= took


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


def test_closed_loop_on_a_prior_trace_reports_the_optimum(tmp_path):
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
    for entity in ("/map/grid/maze", "/map/grid/knowledge", "/map/extent", "/map/agent", "/map/trajectory/goal_0",
                   "/map/trajectory/goal_1", "/map/subgoal", "/map/events/0000_bump", "/plots/goal_samples", "/plots/subgoal_samples", "/map/coordinates",
                   "/plots/belief_size", "/plots/expected_cost", "/plots/planning_seconds", "/log", "/legend"):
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
    # the exact solver past its node budget fails on this trace (a candidate that fails as it runs;
    # an unknown one is refused before any work): dstar's rows, the table and --out must still
    # come, and the exit status says one failed
    trace = recorded(tmp_path, "planner=dstar", "env.world=h:3:5")
    out = tmp_path / "rows.json"
    res = subprocess.run([sys.executable, "-m", "replay", "compare", str(trace), "--planners", "exact", "dstar",
                          "--set", "exact.node_budget=1", "--out", str(out)], cwd=ROOT, capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 1 and "Traceback" not in res.stderr
    assert "2 of 4 candidate runs failed (exact" in res.stderr
    rows = json.loads(out.read_text())
    failed = [r for r in rows if r["error"]]
    assert {(r["planner"], r["mode"]) for r in failed} == {("exact", "open_loop"), ("exact", "closed_loop")}
    assert all("BudgetExceeded: exact search exceeded its budget of 1 nodes" in r["error"] and "\n" not in r["error"]
               for r in failed)
    dstar = [r for r in rows if r["planner"] == "dstar"]
    assert {r["mode"] for r in dstar} == {"recorded", "open_loop", "closed_loop"} and not any(r["error"] for r in dstar)
    table = res.stdout.splitlines()
    assert sum("FAILED" in ln and "exact[node_budget=1]" in ln for ln in table) == 2
    assert any(ln.split()[3:5] == ["dstar", "closed_loop"] for ln in table)  # env world recorded planner mode ...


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
    for entity in ("dstar/path", "astar/path", "dstar/bumps", "astar/bumps", "recorded", "start_goal"):
        assert f"/map/{stem}/goal_0/{entity}" in printed, entity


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


def rows_by_entity(rrd: Path) -> dict[str, int]:
    """The rows each entity of a saved recording holds (``rerun rrd print``, summed over chunks)."""
    import re

    printed = subprocess.run([rerun_cli(), "rrd", "print", str(rrd)], capture_output=True, text=True, timeout=300).stdout
    rows: dict[str, int] = {}
    for n, entity in re.findall(r"with (\d+) rows \([^)]*\) - (\S+) - data columns", printed):
        rows[entity] = rows.get(entity, 0) + int(n)
    return rows


@pytest.mark.parametrize("overrides", [
    ("planner=dstar", "env=pointenv", "env.layout=hard", "lowlevel=scripted", "goals=3"),
    ("planner=bwts", "planner.belief=hv", "env.world=v:4:2"),
])
def test_the_view_holds_every_monitor_event_and_every_subgoals_states(tmp_path, overrides):
    from ink.lowlevel.monitor import Event
    from ink.trace import Subgoal
    from replay.view import view

    trace = recorded(tmp_path, *overrides)
    subgoals = [r.message for r in load(trace).trace.records if isinstance(r.message, Subgoal)]
    events = [(e.kind, tuple(e.cell)) for m in subgoals for e in m.events if e.kind != Event.REACHED]
    assert events, "the run bumped"
    rrd = tmp_path / "v.rrd"
    view(str(trace), save=str(rrd))
    rows = rows_by_entity(rrd)
    drawn = sorted(e for e in rows if e.startswith("/map/events/"))
    assert len(drawn) == len(events) and all(rows[e] == 1 for e in drawn), "one entity per event, logged once"
    assert [e.split("_", 1)[1] for e in drawn] == [k for k, _ in events], "in order, named by kind"
    assert rows["/map/agent"] == sum(len(m.positions) // 2 for m in subgoals), "every state of every subgoal"
    goals = {m.goal_index for m in subgoals}
    assert {e for e in rows if e.startswith("/map/trajectory/")} == {f"/map/trajectory/goal_{g}" for g in goals}


def _row(trace, env, world, planner, mode, goal=0, **values):
    return C.Row(trace, world, goal, planner, mode, env=env, recorded_planner=values.pop("recorded", "dstar"), **values)


def test_report_rows_group_by_env_layout_recorded_planner_and_setting():
    rows = [_row("a", "pointmaze", "u", "dstar", "recorded", steps=4, samples=127, options={"seed": 0}),
            _row("b", "antmaze", "u", "dstar", "recorded", steps=6, samples=1571, options={"seed": 0}),
            _row("c", "antmaze", "u", "dstar", "recorded", steps=8, samples=1000, options={"seed": 1}),
            _row("d", "antmaze", "u", "dstar", "recorded", steps=5, samples=900,
                 options={"seed": 0, "env.executor.budget": 300}),
            _row("e", "antmaze", "u", "bwts", "recorded", steps=5, samples=800, recorded="bwts"),
            # a bench's random pairs are replicates too: they pool as seeds do
            _row("f", "antmaze", "gr_large", "dstar", "recorded", samples=3000, options={"seed": 0, "env.start": [0, 0]}),
            _row("g", "antmaze", "gr_large", "dstar", "recorded", samples=5000, options={"seed": 1, "env.start": [3, 2]})]
    agg = {(a["env"], a["recorded_planner"], json.dumps(a["setting"])): a for a in R.aggregate(rows) if a["world"] == "u"}
    assert agg[("pointmaze", "dstar", "{}")]["samples"] == 127, "PointMaze U is not pooled with AntMaze U"
    assert agg[("antmaze", "dstar", "{}")]["samples"] == (1571 + 1000) / 2, "the seeds are pooled"
    assert agg[("antmaze", "dstar", '{"env.executor.budget": 300}')]["samples"] == 900, "another setting: its own row"
    assert agg[("antmaze", "bwts", "{}")]["goals"] == 1
    large = [a for a in R.aggregate(rows) if a["world"] == "gr_large"]
    assert len(large) == 1 and large[0]["samples"] == 4000 and large[0]["goals"] == 2, "the pairs are pooled"
    assert len(agg) == 4


def test_agreement_is_counted_over_decisions_not_averaged_over_goals():
    rows = [_row("a", "grid", "h", "bwts", "open_loop", 0, decisions=10, agreed=10, agreement=1.0),
            _row("a", "grid", "h", "bwts", "open_loop", 1, decisions=90, agreed=45, agreement=0.5)]
    (a,) = R.aggregate(rows)
    assert a["agreement"] == pytest.approx(0.55) and a["decisions"] == 100  # the mean over goals would say 0.75


def test_paired_differences_have_known_answers_and_honest_intervals():
    # the recorded planner re-run in the same mode is what a candidate pairs with; its recorded run
    # (here 1000 steps a goal: another mode, e.g. the real env) must not enter
    rec = [_row(f"t{i}", "grid", "h", "dstar", "closed_loop", steps=s, sim="grid") for i, s in enumerate((10, 20, 30, 40))]
    recorded_rows = [_row(f"t{i}", "grid", "h", "dstar", "recorded", steps=1000) for i in range(4)]
    scaled = [_row(f"t{i}", "grid", "h", "bwts", "closed_loop", steps=s, sim="grid") for i, s in enumerate((9, 18, 27, 36))]
    (p,) = R.paired(recorded_rows + rec + scaled)  # the recorded planner against itself is no candidate
    assert p["planner"] == "bwts" and p["metric"] == "steps" and p["pairs"] == 4
    assert p["relative"] == pytest.approx(-0.1) and p["relative_ci"] == pytest.approx([-0.1, -0.1])
    assert p["difference"] == pytest.approx(-2.5)
    lo, hi = p["difference_ci"]
    assert -4.0 <= lo <= -2.5 <= hi <= -1.0, "the bootstrap interval of the mean lies within the pairs' range"
    noisy = [_row(f"t{i}", "grid", "h", "bwts", "closed_loop", steps=s, sim="grid") for i, s in enumerate((12, 15, 33, 38))]
    (q,) = R.paired(rec + noisy)
    assert q["relative_ci"][0] < q["relative"] < q["relative_ci"][1], "spread pairs: a real interval around the estimate"
    line = R.format_paired(rec + scaled)[0]
    assert line.startswith("bwts vs dstar re-run (closed loop in the grid world; grid h, 4 goals paired): "
                           "steps -10.0% [-10.0%, -10.0%]")
    other_mode = [_row(f"t{i}", "grid", "h", "bwts", "closed_loop", steps=s, sim="env") for i, s in enumerate((9, 18, 27, 36))]
    assert R.paired(rec + other_mode) == [], "a candidate in another mode than the re-run is not paired with it"


def test_a_sweeps_varying_options_become_columns_and_group_keys_stay_within_their_planner(tmp_path):
    traces = [recorded(tmp_path, f"planner={p}", "env.world=h:3:5", f"seed={s}") for p in ("dstar", "bwts") for s in (0, 1)]
    records = [load(t) for t in traces]
    options = C.varying_options([C.flat_config(r.config) for r in records])
    assert options[0] == {"planner.name": "dstar", "seed": 0} and options[3] == {"planner.name": "bwts", "seed": 1}
    rows = C.compare(records, ["dstar"], {}, ("closed_loop",), progress=False)
    assert all(r.options for r in rows)
    groups = {(a["recorded_planner"], a["mode"]) for a in R.aggregate(rows)}
    assert groups == {("dstar", "recorded"), ("dstar", "closed_loop"), ("bwts", "recorded"), ("bwts", "closed_loop")}


def with_metadata(tmp_path: Path, trace: Path, name: str, **changes: dict) -> Path:
    """A copy of a trace whose metadata records ``changes`` (per metadata record, merged into it)."""
    from ink.trace import TraceWriter, read_trace

    t = read_trace(trace)
    out = tmp_path / f"{name}-{trace.name}"
    meta = {k: {**v, **changes.get(k, {})} for k, v in t.metadata.items()}
    with TraceWriter(out, meta) as w:
        for r in t.records:
            w.emit(r.message)
    return out


def test_reproduce_names_another_commit_and_another_checkpoint_and_nothing_when_they_match(tmp_path):
    from replay.reproduce import reproduce

    trace = recorded(tmp_path, "planner=dstar", "env=pointenv", "env.layout=u", "lowlevel=policy")
    same = reproduce(trace)
    assert same.identical and not any("commit" in d or "checkpoint" in d for d in same.differences), same.differences
    meta = __import__("ink.trace", fromlist=["read_trace"]).read_trace(trace).metadata
    commit = meta.get("git", {}).get("commit")
    other = reproduce(with_metadata(tmp_path, trace, "commit", git={"commit": "f" * 40}))
    assert f"git commit differs: recorded {'f' * 40}, now {commit}" in other.differences
    # a recorded checkpoint SHA that sorts before the real one: compared for equality, not order
    shifted = reproduce(with_metadata(tmp_path, trace, "sha", lowlevel={"sha256": "0" * 64}))
    assert [d for d in shifted.differences if d.startswith("low-level checkpoint differs:")], shifted.differences
    assert f"recorded sha256 {'0' * 64}, now {meta['lowlevel']['sha256']}" in " ".join(shifted.differences)


def test_varying_options_match_their_definition_on_random_sweeps():
    """Against the definition, run by brute force: a key is kept for a run where its value differs
    among the runs it is compared with (every run; for a group's own key, the runs of the same
    option of that group), a missing key counting as a value of its own."""
    import random

    def brute(flats):
        out = []
        for f in flats:
            kept = {}
            for k in sorted({k for g in flats for k in g if not k.startswith(C.NOT_OPTIONS)}):
                group = k.split(".")[0]
                peers = [g for g in flats if g.get(f"{group}.name") == f.get(f"{group}.name")] \
                    if group in ("planner", "env", "lowlevel") and k != f"{group}.name" else flats
                if k in f and len({json.dumps(g.get(k)) for g in peers}) > 1:
                    kept[k] = f[k]
            out.append(kept)
        return out

    rng = random.Random(0)
    for _ in range(200):
        flats = []
        for _ in range(rng.randint(1, 7)):
            f = {"seed": rng.randint(0, 2), "planner.name": rng.choice(["dstar", "bwts"]), "logs_dir": rng.choice("ab")}
            if f["planner.name"] == "bwts" or rng.random() < 0.2:
                f["planner.iterations"] = rng.choice([100, 200])
            if rng.random() < 0.5:
                f["env.layout"] = rng.choice(["u", "hard", [1, 2]])
            flats.append(f)
        assert C.varying_options(flats) == brute(flats), flats


def test_the_plot_has_one_panel_per_metric_the_rows_have(tmp_path, monkeypatch):
    """Open-loop rows only: one panel (agreement), no empty ones; with recorded and closed-loop rows
    too: steps and bumps, and samples where the rows have them."""
    from matplotlib.figure import Figure

    panels, colours = [], []
    def savefig(self, path, *a, **k):  # the panels; an empty file where the plot goes (renamed into place)
        panels.append([ax.get_title() for ax in self.axes])
        colours.append([[p.get_facecolor() for p in ax.patches] for ax in self.axes])
        Path(path).write_bytes(b"")

    monkeypatch.setattr(Figure, "savefig", savefig)
    limits = []
    monkeypatch.setattr(Figure, "tight_layout", lambda self, *a, **k: limits.append(self.axes[0].get_ylim()))
    ol = [_row(f"t{i}", "grid", "h", "bwts", "open_loop", decisions=10, agreed=7 + i, agreement=(7 + i) / 10) for i in range(3)]
    R.plot(ol, str(tmp_path / "a.png"))
    assert panels[-1] == ["agreement with the recorded decisions"]
    assert limits[-1] == (0.0, 1.05)  # agreement is a fraction: the whole of 0..1 shown
    cl = [_row(f"t{i}", "grid", "h", "bwts", "closed_loop", steps=9 + i, bumps=i) for i in range(3)]
    R.plot(ol + cl, str(tmp_path / "b.png"))
    assert panels[-1] == ["agreement with the recorded decisions", "high-level steps per goal", "bumps per goal"]
    from matplotlib.colors import to_rgba

    assert colours[-1][1] == [to_rgba("tab:orange")]  # a closed-loop bar is orange (a mutant made it the recorded grey)


def test_an_error_row_names_the_exception_and_the_first_line_of_its_message():
    assert C.error_line(ValueError("the map is 3x3\n  (more detail)")) == "ValueError: the map is 3x3"
    assert C.error_line(KeyError()) == "KeyError"


def test_a_corpus_compare_holds_only_its_rows_unless_the_view_asks_for_the_paths():
    """The parent of a corpus compare holds tens of thousands of rows: each row has no per-instance
    dict (slots), and the runs' cells and bumps are kept only for the view (two mutants kept them
    always, or gave rows a dict, and no test saw it)."""
    golden = Path(__file__).resolve().parent / "data" / "golden" / "grid-dstar.mcap"
    configs = [C.flat_config(load(golden).config)]
    plain = C.compare_paths([str(golden)], ["dstar"], {}, configs, modes=["closed_loop"])
    assert plain.rows and plain.paths == {}
    assert not hasattr(plain.rows[0], "__dict__")
    viewed = C.compare_paths([str(golden)], ["dstar"], {}, configs, modes=["closed_loop"], view=True)
    assert [r.steps for r in viewed.rows] == [r.steps for r in plain.rows] and viewed.paths[str(golden)]


def test_divergence_is_counted_for_open_loop_rows_alone():
    """``aggregate``'s "diverged": how many open-loop goals left the recorded decisions; a recorded or
    closed-loop line has none to count (a mutant counted 0 for recorded lines: ``>=`` on the mode)."""
    rows = [_row("a", "grid", "h", "dstar", "recorded", steps=9),
            _row("a", "grid", "h", "bwts", "open_loop", decisions=9, agreed=7, agreement=7 / 9, first_divergence=2),
            _row("a", "grid", "h", "bwts", "closed_loop", steps=8)]
    by_mode = {a["mode"]: a["diverged"] for a in R.aggregate(rows)}
    assert by_mode == {"recorded": None, "open_loop": 1, "closed_loop": None}


def test_set_takes_planner_keys_for_every_candidate_and_names_a_head_that_is_no_planner():
    """``--set planner.KEY=VALUE`` goes to every candidate; a head that is neither ``planner`` nor a
    planner is refused as such, whatever its place in the alphabet (a mutant compared the head to
    "planner" with ``<=``: it refused planner.KEY and called zzz "not a candidate")."""
    from ink.config import ConfigError

    assert C.candidate_overrides(["planner.iterations=50"], ["bwts"]) == {"bwts": ["planner.iterations=50"]}
    for head in ("aaa", "zzz"):
        with pytest.raises(ConfigError, match=f"'{head}' is not a planner"):
            C.candidate_overrides([f"{head}.x=1"], ["bwts"])


def test_a_reproduce_report_counts_what_a_cut_lost_and_cuts_long_values_at_their_limit():
    """The lines of ``replay reproduce``'s report: a cut trace's "lost at least N more" is the re-run's
    messages less the recorded ones; a divergent value is shown whole up to 200 characters of its
    repr and cut after (two mutants: ``<<`` for ``-``, ``is not`` for ``<=``)."""
    from replay.reproduce import Report, _short

    text = Report("t.mcap", 7, 10, None, cut="killed").text()
    assert "the cut lost at least 3 more" in text
    exact = "x" * 198  # its repr, quotes and all, is 200 characters
    assert _short(exact) == repr(exact) and _short(3) == "3" and _short("x" * 197) == repr("x" * 197)  # short: whole
    long = "y" * 500
    assert _short(long) == repr(long)[:200] + "... (502 characters)"


def test_bump_cells_are_the_bumps_alone_and_the_cstar_line_spans_its_bar(tmp_path, monkeypatch):
    """``bump_cells`` keeps the bump events of /subgoal records, not the stalls, timeouts or falls
    that follow "bump" in the alphabet (a mutant used ``>=``); the plot's C* line is drawn across
    its bar, 0.8 wide (a mutant drew it from i - 0.4 to i - 0.4)."""
    import msgspec
    from matplotlib.figure import Figure

    from ink.trace import Subgoal, read_trace
    from ink.trace.messages import Event, MonitorEvent

    golden = Path(__file__).resolve().parent / "data" / "golden" / "pointenv-dstar.mcap"
    sub = next(m for m in read_trace(golden).on("/subgoal") if isinstance(m, Subgoal))
    events = [MonitorEvent(Event.STALLED, (1, 1), -1), MonitorEvent(Event.BUMP, (2, 3), -1),
              MonitorEvent(Event.TIMEOUT, (4, 4), -1)]
    msgs = [msgspec.structs.replace(sub, events=[e]) for e in events]
    assert C.bump_cells(msgs) == [[2, 3]]
    spans = []
    def savefig(self, path, *a, **k):
        spans.extend(seg[:, 0].tolist() for ax in self.axes for coll in ax.collections for seg in coll.get_segments()
                     if seg[0, 1] == seg[-1, 1] == 8.0)  # the C* lines (the error bars are vertical)
        Path(path).write_bytes(b"")
    monkeypatch.setattr(Figure, "savefig", savefig)
    rows = [_row(f"t{i}", "grid", "h", "bwts", "closed_loop", steps=9 + i, bumps=i, cstar=8.0) for i in range(3)]
    R.plot(rows, str(tmp_path / "c.png"))
    assert spans and all(abs((hi - lo) - 0.8) < 1e-9 for lo, hi in spans), spans


def test_the_report_prints_the_open_loop_gap_of_a_goal_without_decisions(capsys):
    """``print_report`` says when a recorded goal is missing from the open-loop rows (the agent
    began at its goal); a mutant skipped those lines and no test read the printed report."""
    rows = [_row("t", "grid", "h", "dstar", "recorded", goal=g, steps=s) for g, s in ((0, 9), (1, 0))]
    rows.append(_row("t", "grid", "h", "bwts", "open_loop", goal=0, decisions=9, agreed=9, agreement=1.0))
    R.print_report(rows)
    out = capsys.readouterr().out
    assert "open loop: t: 1 of 2 goals had no decision to re-decide" in out, out


def test_a_corpus_reproduce_counts_each_difference_over_its_traces():
    """``corpus_lines``: a difference of versions shared by two of two traces says "(2 of 2 traces)"
    (a mutant counted each twice)."""
    from replay.reproduce import corpus_lines

    rep = {"trace": "t", "old": 3, "new": 3, "first": None, "differences": ["ink 0.1.0 -> 0.2.0"], "cut": "", "warnings": []}
    lines, ok = corpus_lines([{"report": {**rep, "trace": "a"}}, {"report": {**rep, "trace": "b"}}])
    assert "ink 0.1.0 -> 0.2.0 (2 of 2 traces)" in lines and ok, lines


def test_one_open_loop_row_has_no_error_bar_on_its_agreement(tmp_path, monkeypatch):
    """With one row there is no interval: the agreement bar's error bar has no length (a mutant
    drew one of length 1 below it)."""
    from matplotlib.figure import Figure

    lengths = []
    def savefig(self, path, *a, **k):
        ax = self.axes[0]
        lengths.extend(abs(seg[-1, 1] - seg[0, 1]) for coll in ax.collections for seg in coll.get_segments()
                       if seg[0, 0] == seg[-1, 0])  # the vertical error bars
        Path(path).write_bytes(b"")
    monkeypatch.setattr(Figure, "savefig", savefig)
    R.plot([_row("t0", "grid", "h", "bwts", "open_loop", decisions=10, agreed=7, agreement=0.7)], str(tmp_path / "a.png"))
    assert lengths == [0.0], lengths


def test_report_of_rows_whose_traces_are_gone_says_how_many_and_keeps_their_options(tmp_path):
    """Rows files from elsewhere (their traces not here): the report keeps each file's options and
    says how many traces it could not read, the first named, "..." only when there are more."""
    import json

    from replay.report import read_rows

    def rows_file(name: str, traces: list[str]) -> str:
        path = tmp_path / name
        path.write_text(json.dumps([{"trace": t, "world": "h:3:5", "goal_index": 0, "planner": "dstar", "mode": "recorded",
                                     "options": {"seed": i}} for i, t in enumerate(traces)]))
        return str(path)

    gone = [str(tmp_path / "a.mcap"), str(tmp_path / "b.mcap")]
    rows, notes = read_rows([rows_file("two.json", gone)])
    assert [r.options for r in rows] == [{"seed": 0}, {"seed": 1}]
    assert notes == [f"warning: 2 of 2 traces are not readable here ({gone[0]}, ...): the rows keep the options each "
                     "compare found, so an option that is constant within a file but varies across them does not split the groups"]
    here = str(ROOT / "tests" / "data" / "golden" / "grid-dstar.mcap")
    _, notes = read_rows([rows_file("one.json", [gone[0], here])])
    assert notes[0].startswith(f"warning: 1 of 2 traces are not readable here ({gone[0]}): the rows keep")


def test_the_plots_bars_pool_agreement_over_decisions_and_take_t_intervals_elsewhere(tmp_path, monkeypatch):
    """Agreement: decisions agreed over decisions made, pooled (7 + 27 of 10 + 30: 0.85, not the
    rows' mean 0.8); steps: their mean with a t interval (10 and 14: 12 +- 12.71 * 2.83 / 1.41).
    Six closed-loop groups widen each panel to 0.8 inch a bar (4.8, past the 4.2 floor)."""
    import numpy as np
    from matplotlib.figure import Figure
    from scipy import stats

    seen = {}

    def savefig(self, path, *a, **k):
        seen["width"] = self.get_size_inches()[0]
        for ax in self.axes:
            seen[ax.get_title()] = ([p.get_height() for p in ax.patches],
                                    [abs(s[-1, 1] - s[0, 1]) for c in ax.collections for s in c.get_segments() if s[0, 0] == s[-1, 0]])
        Path(path).write_bytes(b"")

    monkeypatch.setattr(Figure, "savefig", savefig)
    rows = [_row("t0", "grid", "h", "bwts", "open_loop", decisions=10, agreed=7, agreement=0.7),
            _row("t1", "grid", "h", "bwts", "open_loop", goal=1, decisions=30, agreed=27, agreement=0.9),
            _row("t0", "grid", "h", "dstar", "closed_loop", steps=10),
            _row("t1", "grid", "h", "dstar", "closed_loop", goal=1, steps=14)]
    rows += [_row("t0", "grid", f"w{i}", "dstar", "closed_loop", steps=5) for i in range(5)]  # five more groups
    R.plot(rows, str(tmp_path / "p.png"))
    heights, _ = seen["agreement with the recorded decisions"]
    assert heights == [pytest.approx(0.85)]
    heights, bars = seen["high-level steps per goal"]
    half = stats.t.ppf(0.975, 1) * np.std([10, 14], ddof=1) / np.sqrt(2)
    assert heights[0] == pytest.approx(12) and bars[0] == pytest.approx(2 * half)
    assert seen["width"] == pytest.approx(2 * 0.8 * 6)  # two panels (agreement, steps), six steps bars


def test_the_table_cuts_a_long_world_name_to_its_column():
    table = R.format_table([_row("t0", "grid", "a_world_of_a_long_name", "dstar", "recorded", steps=3)])
    line = next(ln for ln in table.splitlines() if ln.startswith("grid"))
    assert line.split()[1] == "a_world_of_"  # its 11 characters


def test_the_planned_goals_are_the_configs_goals_or_the_envs_tasks_and_the_revisit():
    from types import SimpleNamespace

    from replay.reproduce import planned_goals

    def rec(**config):
        return SimpleNamespace(config=config, episodes=[None] * 7)

    plain = SimpleNamespace(goals=[], starts=[])
    assert [planned_goals(rec(goals=g, revisit=v), plain) for g in (3, 4) for v in (False, True)] == [3, 4, 4, 5]
    assert planned_goals(rec(), plain) == 7  # no goals key: the trace's episodes
    tasks = SimpleNamespace(goals=[(1, 1)] * 5, starts=[(0, 0)] * 5)  # OGBench's env.tasks: the env gives them
    assert planned_goals(rec(goals=1, revisit=True), tasks) == 6


def test_a_corpus_reproduce_names_five_diverged_traces_and_says_dots_only_past_five():
    from replay.reproduce import corpus_lines

    rep = {"trace": "t", "old": 3, "new": 4, "first": None, "differences": [], "cut": "", "warnings": []}
    for n, dots in ((5, False), (6, True)):
        lines, ok = corpus_lines([{"report": {**rep, "trace": f"t{i}"}} for i in range(n)])
        assert not ok and lines[-1] == f"reproduce: {n} traces: 0 identical, {n} diverged: t0, t1, t2, t3, t4" + (" ..." if dots else ""), lines


def test_a_re_run_holds_the_goals_the_trace_holds_and_never_more():
    """``held_goals``: a config of more goals than the trace holds (a cut run) is cut to them; one of
    fewer (goals=3 and the revisit: 4 held) is left as it is."""
    from types import SimpleNamespace

    from omegaconf import OmegaConf

    from replay.reproduce import held_goals

    def rec(goals: int, held: int):
        return SimpleNamespace(config=OmegaConf.create({"goals": goals, "revisit": True}), episodes=[None] * held)

    assert held_goals(rec(3, 4)).goals == 3 and held_goals(rec(4, 4)).goals == 4 and held_goals(rec(9, 4)).goals == 4
    assert held_goals(rec(9, 0)).goals == 1  # a trace cut in its first goal re-runs that goal


def test_open_loops_seconds_per_decision_are_its_decisions_mean_time(tmp_path, monkeypatch):
    """A clock that moves 0.25 s a reading: each decision reads it twice, so each takes 0.25 s."""
    from types import SimpleNamespace

    rec = load(recorded(tmp_path, "planner=dstar", "env.world=h:3:5", "goals=2"))
    ticks = iter(range(10**6))
    monkeypatch.setattr(C, "time", SimpleNamespace(perf_counter=lambda: 0.25 * next(ticks)))
    rows = C.open_loop(rec, "dstar", [])
    assert len(rows) == 2 and all(r.decisions > 1 and r.seconds_per_decision == 0.25 for r in rows), rows


def test_a_whole_trace_of_other_than_its_planned_goals_is_warned_about():
    """``goals_warning``: a whole trace holding fewer or more goals than its config plans gets the
    line; one holding them, or a cut one, does not."""
    from types import SimpleNamespace

    from replay.reproduce import goals_warning

    def rec(held: int, truncated: bool = False):
        trace = SimpleNamespace(truncated=truncated, error="cut" if truncated else "", metadata={})
        return SimpleNamespace(path="t.mcap", trace=trace, episodes=[None] * held)

    assert goals_warning(rec(3), 5) == ["warning: t.mcap: its config plans 5 goals, and it holds 3: re-executed those 3"]
    assert goals_warning(rec(6), 5) and goals_warning(rec(5), 5) == [] and goals_warning(rec(3, truncated=True), 5) == []
