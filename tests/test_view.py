"""The rerun view, read as a researcher reads it: plots that carry information over the whole run
(no panel without data), unknown walls and unknown free cells far apart, events where they
happened and never on top of each other, ended goals faded, the run named, coordinates."""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import msgspec
import numpy as np
import pytest

from replay.rebuild import load
from replay.view import (FADED_C, FREE_C, UNKNOWN_FREE_C, UNKNOWN_WALL_C, WALL_C, Frame, coordinate_labels,
                         event_place, knowledge_image, plots_of, run_title, spread, view)

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "data" / "golden"
RERUN = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")


def luminance(rgba) -> float:
    r, g, b = rgba[:3]
    return 0.2126 * r + 0.7152 * g + 0.0722 * b


def printed(rrd: Path) -> str:
    return subprocess.run([RERUN, "rrd", "print", "-vvv", str(rrd)], capture_output=True, text=True, timeout=300).stdout


def test_the_knowledge_map_tells_every_state_apart_unknown_walls_from_unknown_free_cells():
    state = np.array([[0, 0, 1, 2]], dtype=np.int8)  # unknown, unknown, free, wall
    walls = np.array([[True, False, False, True]])
    img = knowledge_image(state, walls)[0]  # row y = 0
    assert [tuple(c) for c in img] == [UNKNOWN_WALL_C, UNKNOWN_FREE_C, FREE_C, WALL_C]
    assert abs(luminance(UNKNOWN_FREE_C) - luminance(UNKNOWN_WALL_C)) > 80  # was about 14 of 255
    colours = [UNKNOWN_WALL_C, UNKNOWN_FREE_C, FREE_C, WALL_C]
    assert min(np.abs(np.subtract(a[:3], b[:3])).sum() for i, a in enumerate(colours) for b in colours[i + 1:]) > 150


def test_events_at_one_place_are_spread_and_none_hides_another():
    place = np.array([3.0, -4.0])
    points = np.array([spread(place, k, 2.0) for k in range(12)])
    gaps = np.linalg.norm(points[:, None] - points[None], axis=2)[np.triu_indices(12, 1)]
    assert gaps.min() > 0.2 * 2.0 * 0.5  # each apart from every other by more than a marker's radius (0.14 cell)
    assert np.linalg.norm(points - place, axis=1).max() < 0.6 * 2.0  # and near the place: inside its cell or next to it


def test_a_bump_is_drawn_at_its_wall_a_failure_where_the_body_was():
    frame = Frame(load(GOLDEN / "antmaze-dstar.mcap").world)
    body = np.array([1.23, -4.56])
    assert np.allclose(event_place("bump", (2, 1), body, frame), frame.center([(2, 1)])[0])
    for kind in ("failed", "stalled", "timeout"):
        assert np.array_equal(event_place(kind, (2, 1), body, frame), body)


def test_a_subgoal_is_drawn_where_its_execution_drove():
    from types import SimpleNamespace

    frame = Frame(load(GOLDEN / "pointenv-dstar.mcap").world)  # 2 world units a cell, y negated
    centre = SimpleNamespace(cell=[3, 4], target=None)
    point = SimpleNamespace(cell=[3, 4], target=[3.875, 4.5])  # planner.subgoals=polyline: 3/8 of a leg past the centre
    assert np.allclose(frame.aim(centre), [[7.0, -9.0]])
    assert np.allclose(frame.aim(point), [[7.75, -9.0]])


def test_the_edges_carry_cell_coordinates():
    frame = Frame(load(GOLDEN / "pointenv-dstar.mcap").world)  # 11 x 11 knowledge cells
    where, labels = coordinate_labels(frame)
    assert labels[:11] == [str(x) for x in range(11)] and labels[11:] == [str(y) for y in range(11)]
    assert np.allclose(where[:11, 0], frame.center([(x, 0) for x in range(11)])[:, 0])  # under each column
    assert np.allclose(where[11:, 1], frame.center([(0, y) for y in range(11)])[:, 1])  # beside each row


def test_only_the_plots_a_trace_has_values_for():
    dstar, bwts = load(GOLDEN / "grid-dstar.mcap"), load(GOLDEN / "grid-bwts-hv.mcap")
    assert "belief_size" not in plots_of(dstar) and "belief_size" in plots_of(bwts)
    assert {"goal_samples", "planning_seconds"} <= set(plots_of(dstar)) and "subgoal_samples" not in plots_of(dstar)
    assert "subgoal_samples" in plots_of(load(GOLDEN / "pointenv-dstar.mcap"))  # executions of many steps


@pytest.mark.skipif(RERUN is None, reason="rerun's CLI is not installed")
def test_the_saved_view_has_its_plots_over_the_whole_run_its_name_and_faded_goals(tmp_path):
    from ink.trace import EpisodeMsg, Subgoal

    for name, belief in (("grid-dstar", False), ("grid-bwts-hv", True)):
        rec = load(GOLDEN / f"{name}.mcap")
        rrd = tmp_path / f"{name}.rrd"
        view(str(GOLDEN / f"{name}.mcap"), save=str(rrd))
        text = printed(rrd)
        assert ("[belief-set size]" in text) == belief and "[samples per goal]" in text
        assert "[cumulative samples]" not in text  # the y = x line on the step timeline is gone
        last = max(r.message.step for r in rec.trace.records)
        ranges = re.findall(r"\[\{start: \{Absolute=(\d+)\}, end: \{Absolute=(\d+)\}\}\]", text)
        assert ranges and set(ranges) == {("0", str(last + max(1, last // 40)))}, ranges  # every plot: the whole run
        assert f"[{run_title(rec)}]" in text  # the layout is named for the run
    # the trajectory of every ended goal is logged once more, faded; the running one is bright
    rec = load(GOLDEN / "pointenv-dstar.mcap")
    rrd = tmp_path / "p.rrd"
    view(str(GOLDEN / "pointenv-dstar.mcap"), save=str(rrd))
    from tests.test_replay import rows_by_entity

    rows = rows_by_entity(rrd)
    ended = {m.goal_index for m in rec.trace.on("/episode") if isinstance(m, EpisodeMsg) and m.outcome != "running"}
    for g in ended:
        executions = sum(1 for m in rec.trace.on("/subgoal") if isinstance(m, Subgoal) and m.goal_index == g and m.positions)
        assert rows[f"/map/trajectory/goal_{g}"] == executions + 1
    assert FADED_C[3] < 128


def test_a_fall_and_its_righting_are_drawn_at_the_state_they_happened(tmp_path):
    from ink.trace import TraceWriter, read_trace
    from ink.trace.messages import Event, MonitorEvent, Subgoal
    from replay.view import event_state

    assert event_state(5, 40) == 5 and event_state(-1, 40) == 39  # a fall's own state; an ending's last one
    trace = read_trace(GOLDEN / "antmaze-dstar.mcap")
    messages = [r.message for r in trace.records]
    longest = max((m for m in messages if isinstance(m, Subgoal)), key=lambda m: m.samples)
    cell = tuple(longest.from_cell)
    fallen = [MonitorEvent(Event.FELL, cell, 5), MonitorEvent(Event.RIGHTED, cell, 30), *longest.events]
    path = tmp_path / "fell.mcap"
    with TraceWriter(path, {k: v for k, v in trace.metadata.items() if k != "ink"}) as w:
        for m in messages:
            w.emit(msgspec.structs.replace(m, events=fallen) if m is longest else m)
    rrd = tmp_path / "fell.rrd"
    view(str(path), save=str(rrd))
    from tests.test_replay import rows_by_entity

    rows = rows_by_entity(rrd)
    assert sum(1 for e in rows if e.endswith("_fell")) == 1 and sum(1 for e in rows if e.endswith("_righted")) == 1
    from replay.summary import summarize

    text = summarize(read_trace(path))  # python -m replay TRACE: when and where
    assert "falls: 1, righted: 1" in text and f"step {longest.step + 1 + 5}: fell at {cell}" in text
    assert f"step {longest.step + 1 + 30}: righted" in text


def test_bumps_and_stalls_are_warnings_in_the_log_not_debug_noise(tmp_path):
    """The key events of a run are logged at a level rerun shows by default (issue 48): every
    bump of grid-dstar's trace is a WARN line, and no event line is DEBUG."""
    from ink.trace import read_trace

    rrd = tmp_path / "g.rrd"
    view(str(GOLDEN / "grid-dstar.mcap"), save=str(rrd))
    text = printed(rrd)
    bumps = sum(1 for m in read_trace(GOLDEN / "grid-dstar.mcap").on("/subgoal") for e in m.events if e.kind == "bump")
    assert bumps and len(re.findall(r"\[WARN\]\s+┆ \[step \d+: bump at", text)) == bumps
    assert not re.search(r"\[DEBUG\]\s+┆ \[step \d+: \w+ at", text)


def test_the_legends_name_the_colours_the_view_draws():
    """(issue 48) The plan was drawn white over white free cells while the legend said "white =
    the plan"; the compare legend said "blue dot = start" of a green dot."""
    from replay import view as V

    def far(a, b):
        return sum(abs(int(x) - int(y)) for x, y in zip(a[:3], b[:3])) > 300

    assert "black = the plan" in V.LEGEND and sum(V.PLAN_C[:3]) < 100
    assert far(V.PLAN_C, V.FREE_C) and far(V.PLAN_C, V.UNKNOWN_FREE_C)
    assert "green = start" in V.LEGEND and V.START_C[1] == max(V.START_C)
    import inspect

    assert "green dot = start" in inspect.getsource(V._log_compare)


def test_a_cut_trace_says_so_in_the_title_the_log_and_a_marker(tmp_path):
    data = (GOLDEN / "pointenv-dstar.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    rec = load(cut)
    assert run_title(rec).startswith("[CUT] ") and not run_title(load(GOLDEN / "pointenv-dstar.mcap")).startswith("[")
    rrd = tmp_path / "cut.rrd"
    view(str(cut), save=str(rrd))
    text = printed(rrd)
    assert "[CUT] " in text and re.search(r"\[ERROR\]\s+┆ \[step \d+: cut: the run ends here", text)
    from tests.test_replay import rows_by_entity

    assert rows_by_entity(rrd).get("/map/stopped") == 1


def test_a_one_goal_runs_samples_per_goal_is_a_dot_inside_its_plot(tmp_path):
    """The y axis of each plot runs from 0 to 1.15 x its largest value: a run of one goal has one
    value, which autoscaling put on the plot's edge (issue 48)."""
    from ink.trace import read_trace

    path = GOLDEN / "pointmaze-dstar.mcap"
    (end,) = [m for m in read_trace(path).on("/episode") if m.outcome != "running"]
    rrd = tmp_path / "one.rrd"
    view(str(path), save=str(rrd))
    assert f"[[0.0, {1.15 * end.samples:g}]]" in printed(rrd)


def test_the_compare_view_is_titled_by_the_recorded_planner_and_its_numbers_are_the_rows(tmp_path):
    """The compare view's panels say which planner recorded the run and that the paths are in the
    symbolic abstraction; its table of steps and bumps per goal is what compare's own rows say."""
    from replay.compare import compare
    from replay.rebuild import load
    from replay.view import compare_numbers, compare_title

    golden = Path(__file__).parent / "data" / "golden"
    records = [load(str(golden / "grid-dstar.mcap")), load(str(golden / "grid-bwts-hv.mcap"))]
    paths: dict = {}
    rows = compare(records, ["dstar", "astar"], {}, modes=("closed_loop",), progress=False, paths=paths)
    stems = ["grid-dstar", "grid-bwts-hv"]
    assert compare_title(records[0], stems[0]).startswith("recorded dstar on grid")
    assert compare_title(records[1], stems[1]).startswith("recorded bwts on grid")
    table = compare_numbers(records, paths, stems, ["dstar", "astar"])
    for r in (r for r in rows if r.mode == "closed_loop" and r.planner in ("dstar", "astar")):
        stem = stems[[rec.path for rec in records].index(r.trace)]
        line = next(l for l in table.splitlines() if l.startswith(f"| {stem} | {r.goal_index} |"))
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert cells[3 + ["dstar", "astar"].index(r.planner)] == f"{r.steps} steps, {r.bumps} bumps"
    for rec, stem in zip(records, stems):
        for ep in rec.finished:
            line = next(l for l in table.splitlines() if l.startswith(f"| {stem} | {ep.goal_index} |"))
            bumps = sum(e.kind == "bump" for m in rec.trace.on("/subgoal") if m.goal_index == ep.goal_index for e in m.events)
            assert line.split("|")[3].strip() == f"{ep.end.steps} steps, {bumps} bumps"
    import inspect

    from replay import view as V

    assert "symbolic abstraction" in inspect.getsource(V._log_compare)


def test_what_bwts_believed_is_drawn_per_cell_and_its_sets_are_the_recorded_sizes():
    """The belief picture: at each decision of BWTS over a prior, the prior's worlds consistent
    with the map; their number is the belief-set size the run recorded (an independent count:
    the planner's own), and each cell's share is the weighted fraction of them walled there."""
    from replay.view import belief_image, belief_shares

    golden = Path(__file__).parent / "data" / "golden"
    for name in ("grid-bwts-hv.mcap", "pointenv-bwts-w3.mcap"):
        rec = load(str(golden / name))
        shares = belief_shares(rec)
        decisions = [m for m in rec.trace.on("/subgoal")]
        assert shares and len(shares) == len(decisions)
        for _ep, m, knowledge in rec.maps_at_decisions():
            share, n = shares[id(m)]
            assert n == m.belief_size, (name, m.step)
            assert share.shape == rec.shape and ((0 <= share) & (share <= 1)).all()
            from ink.core.grid import FREE, WALL

            known_wall, known_free = knowledge.cells == WALL, knowledge.cells == FREE
            assert (share[known_wall] == 1).all() and (share[known_free] == 0).all(), "a known cell is what every world of the set says"
        first, last = shares[id(decisions[0])][0], shares[id(decisions[-1])][0]
        assert ((first > 0) & (first < 1)).any(), "at the start the set disagrees somewhere"
        assert (np.isin(last, (0.0, 1.0)) | (shares[id(decisions[-1])][1] > 1)).all()
        img = belief_image(last)
        assert tuple(img[last == 0][0]) == (255, 255, 255) if (last == 0).any() else True
    assert belief_shares(load(str(golden / "grid-dstar.mcap"))) is None
    assert belief_shares(load(str(golden / "grid-inkbwts.mcap"))) is None
