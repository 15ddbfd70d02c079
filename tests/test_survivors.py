"""Oracles for the bugs a reviewer planted that the suite let pass (issue #31): each test here fails
on one of them (named in its docstring) and checks the behaviour against an independent answer,
not against the code's own restatement."""

from __future__ import annotations

import importlib.util
import random
import time
from pathlib import Path

import msgspec
import numpy as np
import pytest

from ink.core.grid import FREE, UNKNOWN, WALL, GridMap
from ink.envs.layouts import LayoutError
from ink.core.sight import farthest_in_sight, in_sight
from ink.trace import EpisodeMsg, KnowledgeUpdate, Subgoal, TraceError, TraceWriter, WorldMsg, read_trace
from ink.trace.messages import Event, MonitorEvent

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = ROOT / "tests" / "data" / "golden"


# -- the golden oracle: reproduce sees every field ------------------------------------------------

#: the /world fields replay rebuilds the run from (the maze, its pair, its resolution): a tampered one
#: gives another run, which must still diverge, though not necessarily at /world
REBUILT_FROM = {"layout", "start", "goal", "resolution"}
#: the layout's name is one of those inputs and changes nothing the run does: a tampered name is
#: taken as the recorded one (the one field this oracle cannot see)
NAME_ONLY = {"layout_name"}
#: a value of each optional field's type, for a field the trace left null
FILL = {"belief_size": 7, "expected_cost": 3.5, "path": [[0, 0]], "strategy": "goal:left", "orientation": [1.0, 0, 0, 0],
        "joints": [0.0] * 8, "crossed": [[0, 0]], "grid_shape": [3, 3]}


def _tampered(value, field: str):
    """``value`` changed a little, keeping its type (so the trace still decodes)."""
    if value is None:
        return FILL[field]
    if isinstance(value, bool):
        return not value
    if isinstance(value, int):
        return value + 1
    if isinstance(value, float):
        return value + 0.5
    if isinstance(value, str):  # a value of the field's own vocabulary where it has one
        return {"free": "wall", "wall": "free", "reached": "step_cap"}.get(value, value + "x")
    if isinstance(value, list) and value and isinstance(value[0], MonitorEvent):
        e = value[0]
        other = Event.STALLED if e.kind != Event.STALLED else Event.TIMEOUT
        return [MonitorEvent(other, e.cell), *value[1:]]
    if isinstance(value, list) and value and isinstance(value[0], str):
        row = value[0]
        return [("." if row[0] == "#" else "#") + row[1:], *value[1:]]
    if isinstance(value, list) and value:
        return [_tampered(value[0], field), *value[1:]]
    return [0] if field != "events" else [MonitorEvent(Event.STALLED, (0, 0))]


def _write(trace, records, path: Path) -> None:
    with TraceWriter(path, {k: v for k, v in trace.metadata.items() if k != "ink"}) as w:
        for m in records:
            w.emit(m)


def _cases(trace) -> list[tuple[int, str]]:
    """(message index, field) for every field of every message type in the trace: each type's first
    message whose field is set, else its first message."""
    out, seen = [], set()
    last_end = max(i for i, r in enumerate(trace.records) if isinstance(r.message, EpisodeMsg))
    for i, r in enumerate(trace.records):
        if isinstance(r.message, EpisodeMsg) and i != last_end:
            continue  # a goal's end record (a start's outcome changed would end a goal never started)
        t = type(r.message)
        for f in t.__struct_fields__:
            if f == "seconds" or (t, f) in seen:
                continue
            if getattr(r.message, f) not in (None, [], "") or i == len(trace.records) - 1 or f in FILL:
                seen.add((t, f))
                out.append((i, f))
    return out


@pytest.mark.parametrize("name", ["grid-dstar", "antmaze-dstar"])  # every message type; the body's fields
def test_reproduce_finds_a_tampered_value_in_every_field_and_names_it(name, tmp_path):
    """Survivor: ``positions`` (or any field) added to what reproduce ignores as wall-clock."""
    from replay.reproduce import reproduce

    trace = read_trace(GOLDEN / f"{name}.mcap")
    cases = _cases(trace)
    types = {type(trace.records[i].message) for i, _ in cases}
    assert {WorldMsg, EpisodeMsg, Subgoal} <= types
    if name.startswith("antmaze"):  # the body's own fields (the others are the grid's and point env's)
        cases = [(i, f) for i, f in cases if f in ("positions", "orientation", "joints", "end_cell")]
        assert {f for _, f in cases} == {"positions", "orientation", "joints", "end_cell"}
    for i, f in cases:
        records = [r.message for r in trace.records]
        records[i] = msgspec.structs.replace(records[i], **{f: _tampered(getattr(records[i], f), f)})
        path = tmp_path / f"{i}-{f}.mcap"
        _write(trace, records, path)
        try:
            report = reproduce(path)
        except LayoutError:  # a tampered maze the recorded pair no longer fits: refused, not passed
            assert isinstance(records[i], WorldMsg) and f in REBUILT_FROM
            continue
        except TraceError as exc:  # a value that makes no sense (ink.trace.checks): refused, naming the message
            named = [f"message {i} on {records[i].channel}"]
            if f == "step":  # a step moved on is out of order at the message after it
                named.append(f"message {i + 1} on")
            assert any(n in str(exc) for n in named), (f, str(exc))
            continue
        if isinstance(records[i], WorldMsg) and f in NAME_ONLY:
            continue
        assert not report.identical, f"{name}: message {i} {f} tampered, reported identical"
        if not (isinstance(records[i], WorldMsg) and f in REBUILT_FROM):
            assert report.first["index"] == i and report.first["field"].split("[")[0].split(".")[0] == f, (f, report.first)


def test_wall_clock_fields_alone_are_ignored(tmp_path):
    from replay.reproduce import reproduce

    trace = read_trace(GOLDEN / "grid-dstar.mcap")
    records = [msgspec.structs.replace(r.message, seconds=r.message.seconds + 9.0) if hasattr(r.message, "seconds")
               else r.message for r in trace.records]
    _write(trace, records, tmp_path / "t.mcap")
    assert reproduce(tmp_path / "t.mcap").identical


# -- the statistics against known distributions and hand-computed cases ---------------------------


def test_a_95_percent_bootstrap_interval_covers_the_true_mean_about_95_percent_of_the_time():
    """Survivor: a 90% interval printed as 95% (it covers about 0.89 of the time)."""
    from ink.bench.paired import bootstrap_mean, bootstrap_ratio

    rng = np.random.default_rng(11)
    draws, n = 500, 40
    hits_mean = hits_ratio = 0
    truth_ratio = np.exp(0.1 + 0.2 ** 2 / 2) - 1.0  # E[base * lognormal] / E[base] - 1
    for i in range(draws):
        x = rng.normal(3.0, 2.0, n)
        lo, hi = bootstrap_mean(x, resamples=2000, seed=i)
        hits_mean += lo <= 3.0 <= hi
        base = rng.uniform(50, 150, n)
        cand = base * np.exp(rng.normal(0.1, 0.2, n))
        lo, hi = bootstrap_ratio(cand, base, resamples=2000, seed=i)
        hits_ratio += lo <= truth_ratio <= hi
    # a percentile bootstrap of n = 40 covers a little under its level (here 0.942 for the mean,
    # 0.918 for the skewed ratio; a 90% interval: 0.892 and 0.872); 500 seeded draws, sd 0.01
    assert 0.925 <= hits_mean / draws <= 0.975, hits_mean / draws
    assert 0.895 <= hits_ratio / draws <= 0.97, hits_ratio / draws


def test_the_relative_change_is_the_ratio_of_totals_on_uneven_pairs():
    """Survivor: the mean of per-pair ratios instead (here +45% instead of -8.9%)."""
    from ink.bench.paired import paired_difference

    p = paired_difference(np.array([2.0, 90.0]), np.array([1.0, 100.0]))
    assert p["relative"] == pytest.approx(92 / 101 - 1)  # hand-computed: 92 steps against 101
    p = paired_difference(np.array([10.0, 10.0, 230.0]), np.array([20.0, 20.0, 200.0]))
    assert p["relative"] == pytest.approx(250 / 240 - 1)  # +4.2%, where the mean ratio says -23.3%
    assert p["difference"] == pytest.approx((-10 - 10 + 30) / 3)


def test_a_start_goal_pair_is_pooled_as_a_replicate_as_a_seed_is():
    """Survivor: ``env.goal`` no longer among the replicates (each goal its own report line)."""
    from replay import report as R
    from replay.compare import Row

    rows = [Row(f"t{i}", "gr_large", 0, "dstar", "recorded", steps=s, env="antmaze", recorded_planner="dstar",
                options={"seed": i, "env.goal": g, "env.start": [0, 0]}) for i, (s, g) in enumerate([(4, [1, 1]), (8, [2, 2])])]
    (line,) = R.aggregate(rows)
    assert line["goals"] == 2 and line["steps"] == 6 and line["setting"] == {}


# -- what replay counts as a finished goal ---------------------------------------------------------


def test_open_loop_rows_and_finished_goals_leave_out_cut_and_interrupted_goals(half_cut_trace):
    """Survivors: unfinished goals counted in open-loop rows; interrupted goals counted as finished."""
    from replay import compare as C
    from replay.rebuild import Episode, load

    cut = half_cut_trace
    rec = load(cut)
    ended = {m.goal_index for m in read_trace(cut).on("/episode") if m.outcome not in ("running", "interrupted")}
    started = {m.goal_index for m in read_trace(cut).on("/episode") if m.outcome == "running"}
    assert started - ended, "the cut leaves a goal unfinished"
    rows = C.open_loop(rec, "dstar", [])
    assert {r.goal_index for r in rows} == ended and {ep.goal_index for ep in rec.finished} == ended
    end = EpisodeMsg(5, [0, 0], [1, 1], "interrupted", 3)
    assert not Episode(0, (0, 0), (1, 1), end).finished and not Episode(0, (0, 0), (1, 1), None).finished
    assert Episode(0, (0, 0), (1, 1), EpisodeMsg(5, [0, 0], [1, 1], "step_cap", 3)).finished


# -- the flusher: every period, not just the first ---------------------------------------------------


def test_the_flusher_keeps_flushing_period_after_period(tmp_path):
    """Survivor: a flusher that flushes once and stops (the SIGKILL promise then fails after 0.5 s)."""
    path = tmp_path / "t.mcap"
    w = TraceWriter(path, flush_seconds=0.2)
    try:
        for batch in range(3):  # three periods, nothing else writing in between
            for i in range(50):
                w.emit(KnowledgeUpdate(100 * batch + i, [0, 0], "free"))
            before, deadline = path.stat().st_size, time.time() + 30
            while path.stat().st_size == before and time.time() < deadline:
                time.sleep(0.05)
            time.sleep(0.1)
            snapshot = tmp_path / f"killed{batch}.mcap"
            snapshot.write_bytes(path.read_bytes())  # what a SIGKILL now would leave
            steps = [r.message.step for r in read_trace(snapshot).records]
            assert steps == [100 * b + i for b in range(batch + 1) for i in range(50)], f"period {batch + 1}"
    finally:
        w.close()


# -- line of sight --------------------------------------------------------------------------------


def _random_walk(rng: random.Random, shape: tuple[int, int], length: int) -> list[tuple[int, int]]:
    h, w = shape
    path = [(rng.randrange(w), rng.randrange(h))]
    while len(path) < length:
        x, y = path[-1]
        steps = [(x + dx, y + dy) for dx, dy in ((0, 1), (1, 0), (0, -1), (-1, 0))
                 if 0 <= x + dx < w and 0 <= y + dy < h and (x + dx, y + dy) not in path]
        if not steps:
            break
        path.append(rng.choice(steps))
    return path


def test_farthest_in_sight_is_the_farthest_path_cell_in_sight_on_random_maps():
    """Survivor: "the first cell out of sight, minus one" (differs where sight returns along a path).
    Oracle: every path cell tried, the largest index in sight and within reach (``in_sight`` has its
    own brute-force oracle in test_sight.py)."""
    rng = random.Random(5)
    differ_from_first_gap = 0
    for _ in range(3000):
        shape = (rng.randint(3, 8), rng.randint(3, 8))
        cells = np.array([[rng.choice((FREE, FREE, FREE, UNKNOWN, WALL)) for _ in range(shape[1])] for _ in range(shape[0])],
                         dtype=np.int8)
        path = _random_walk(rng, shape, rng.randint(1, 14))
        for x, y in path:
            cells[y, x] = FREE
        reach, clearance = rng.choice((2.0, 3.5, 100.0)), rng.choice((0.0, 0.1, 0.3))
        ok = [i for i in range(2, len(path)) if np.hypot(path[i][0] - path[0][0], path[i][1] - path[0][1]) <= reach + 1e-9
              and in_sight(cells, path[0], path[i], clearance)]
        expected = max(ok) if ok else (1 if len(path) > 1 else 0)
        assert farthest_in_sight(cells, path, reach, clearance) == expected, (path, reach, clearance)
        first_gap = next((i - 1 for i in range(2, len(path)) if i not in ok), len(path) - 1)
        differ_from_first_gap += len(path) > 2 and max(first_gap, 1) != expected
    assert differ_from_first_gap > 20, "the maps exercise paths whose sight returns"


class _Scripted:
    """A planner that answers each cell with a given path (subgoal: its next cell)."""

    name = "scripted"

    def __init__(self, paths: dict) -> None:
        self.paths = paths

    def reset(self, *_):
        pass

    def decide(self, knowledge, cell):
        from ink.planners.base import Decision

        path = self.paths[cell]
        return Decision(path[1], path=path)


def test_a_straight_move_that_arrived_leaves_no_fallback_behind():
    """Survivor: the fallback state left stale after a straight move that arrived (a later decision
    then falls back to one cell although nothing stopped short)."""
    from ink.planners.subgoals import LineOfSight

    known = GridMap.unknown((6, 6))
    known.cells[:] = FREE
    paths = {(0, 0): [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0), (5, 0)],
             (5, 0): [(5, 0), (5, 1)],  # a one-cell move: no straight move
             (5, 1): [(5, 1), (5, 2), (5, 3), (5, 4)]}
    planner = LineOfSight(_Scripted(paths), reach=10.0, clearance=0.1)
    planner.reset(known, (0, 0), (5, 4))
    assert planner.decide(known, (0, 0)).subgoal == (5, 0)
    assert planner.decide(known, (5, 0)).subgoal == (5, 1)  # arrived; then the path's next cell
    assert planner.decide(known, (5, 1)).subgoal == (5, 4) and planner.fell_back == 0



def test_a_path_that_does_not_start_at_the_agents_cell_is_passed_on_as_it_is():
    """Survivor: a plug-in's path from another cell (before the agent's, in tuple order, or after) is
    not one to move a subgoal along: the decision stands."""
    from ink.planners.subgoals import LineOfSight

    known = GridMap.unknown((6, 6))
    known.cells[:] = FREE
    paths = {(3, 0): [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0), (5, 0)],
             (0, 1): [(5, 5), (4, 5), (3, 5), (2, 5), (1, 5), (0, 5)]}
    planner = LineOfSight(_Scripted(paths), reach=10.0, clearance=0.1)
    planner.reset(known, (3, 0), (5, 0))
    assert planner.decide(known, (3, 0)).subgoal == (1, 0)
    assert planner.decide(known, (0, 1)).subgoal == (4, 5) and planner.skipped == 0


def test_a_straight_move_that_arrived_may_be_made_again_from_the_same_cell():
    """Survivor: an arrived straight move counted as one that did not arrive (so, back at its cell
    later in the goal, the agent would get one cell instead of the same move)."""
    from ink.planners.base import Executed
    from ink.planners.subgoals import LineOfSight

    known = GridMap.unknown((6, 6))
    known.cells[:] = FREE
    paths = {(0, 0): [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0), (5, 0)], (5, 0): [(5, 0), (4, 0), (3, 0), (2, 0), (1, 0), (0, 0)]}
    planner = LineOfSight(_Scripted(paths), reach=10.0, clearance=0.1)
    planner.reset(known, (0, 0), (5, 5))
    for there, back in (((0, 0), (5, 0)), ((5, 0), (0, 0)), ((0, 0), (5, 0))):
        d = planner.decide(known, there)
        assert d.subgoal == back, (there, d.subgoal)
        planner.observe(Executed(d.subgoal, back))  # arrived
    assert planner.fell_back == 0


def test_a_one_cell_move_that_did_not_arrive_is_no_missed_straight_move():
    """Survivor: a one-cell move that bumped (no straight move made) counted as a missed straight
    move, so the next decision fell back to one cell although it could move straight."""
    from ink.planners.base import Executed
    from ink.planners.subgoals import LineOfSight

    known = GridMap.unknown((6, 6))
    known.cells[:] = FREE
    paths = {(0, 0): [(0, 0), (0, 1)], (0, 1): [(0, 1), (1, 1), (2, 1), (3, 1)]}
    planner = LineOfSight(_Scripted(paths), reach=10.0, clearance=0.1)
    planner.reset(known, (0, 0), (3, 1))
    d = planner.decide(known, (0, 0))
    assert d.subgoal == (0, 1)  # one cell: no straight move
    planner.observe(Executed(d.subgoal, (0, 0), ("bump",)))  # it did not arrive
    paths[(0, 0)] = [(0, 0), (1, 0), (2, 0), (3, 0), (3, 1)]  # the map learned the wall: another way, straight
    assert planner.decide(known, (0, 0)).subgoal == (3, 1) and planner.fell_back == 0  # the farthest path cell in sight

# -- the ant's controller and the executor ------------------------------------------------------------


class _Inner:
    name, trained_reach = "policy", 1.0

    def __init__(self):
        self.targets = []

    def start(self, obs, target):
        pass

    def act(self, obs, target):
        self.targets.append(np.array(target, dtype=float))
        return np.zeros(8)


def test_the_ants_unsticking_starts_afresh_with_each_subgoal():
    """Survivor: the per-subgoal reset of the controller's progress and shaking state removed."""
    from ink.config import AntConf
    from ink.envs.abstraction import Abstraction
    from ink.lowlevel.ant import AntController

    conf = AntConf(name="ant", checkpoint=None, radius=0.3, carrot=None, stochastic=False, threads=1,
                   unstick_after=5, unstick_steps=3, min_progress=0.01, righting=None,
                   right_below=0.8, right_until=0.85, right_for=1600)
    inner = _Inner()
    ant = AntController(inner, Abstraction((3, 3), scale=4.0), conf, seed=0)
    obs, a, b = np.zeros(29), np.array([2.0, 0.0]), np.array([0.0, 2.0])
    ant.start(obs, a)
    for _ in range(6):  # the first step sets the best distance; 5 more without progress: it wanders
        ant.act(obs, a)
    assert not np.allclose(inner.targets[-1], a), "it wanders after unstick_after steps without progress"
    ant.start(obs, b)  # a new subgoal mid-shake: its first steps go to it
    for _ in range(4):
        ant.act(obs, b)
    assert all(np.allclose(t, b) for t in inner.targets[-4:]), "no shaking or stall count carried over"


class _FallingEnv:
    """A body that steps one cell east each step and is on its back after the second."""

    def __init__(self):
        from ink.envs.abstraction import Abstraction

        self.abstraction = Abstraction((1, 5), scale=1.0)
        self.t = 0

    def position(self, obs):
        return np.array([0.5 + obs[0], 0.5])

    def controller_obs(self, obs):
        return obs

    def state_extras(self, obs):
        return {}

    def failed(self, obs):
        return obs[0] >= 2

    def step(self, action):
        self.t += 1
        return np.array([float(self.t)]), 0.0, False, False, {}


def test_the_cell_the_body_fell_in_is_learned_before_the_failure():
    """Survivor: the fallen-in cell dropped from the cells passed (the map then never learns it free)."""
    from ink.lowlevel.continuous import MonitoredExecutor, ScriptedController
    from ink.lowlevel.monitor import observations

    ex = MonitoredExecutor(ScriptedController(), radius=0.1, stall_steps=50, budget=50, min_progress=0.0)
    _, execution = ex.execute(_FallingEnv(), np.array([0.0]), (4, 0))
    assert execution.events[0].kind == Event.FAILED and execution.cell == (2, 0)
    assert execution.passed == [(1, 0), (2, 0)] and ((2, 0), FREE) in observations(execution)


# -- the package -------------------------------------------------------------------------------------


def test_ink_is_one_regular_package_that_ships_py_typed():
    """A namespace package merges two checkouts on the path silently (a deleted module is imported
    from the other): ``ink`` has its ``__init__.py``, one location, and the ``py.typed`` pyproject ships."""
    spec = importlib.util.find_spec("ink")
    assert spec.origin is not None and spec.origin.endswith("__init__.py"), spec
    assert len(list(spec.submodule_search_locations)) == 1
    assert (Path(spec.origin).parent / "py.typed").is_file()
    import tomllib

    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "py.typed" in data["tool"]["setuptools"]["package-data"]["ink"]


def test_a_polyline_subgoals_target_lies_in_its_cell():
    """Survivor: the polyline rule's target point with its x taken from its y. A path that turns
    off the diagonal: the point beyond the farthest cell in sight lies in the subgoal's cell."""
    from ink.planners.subgoals import LineOfSight

    known = GridMap.unknown((6, 6))
    known.cells[:] = FREE
    known.cells[1:, 1:4] = WALL  # a wall the path turns around
    paths = {(0, 0): [(0, 0), (1, 0), (2, 0), (3, 0), (4, 0), (4, 1), (4, 2), (4, 3)]}
    planner = LineOfSight(_Scripted(paths), reach=10.0, clearance=0.1, rule="polyline")
    planner.reset(known, (0, 0), (4, 3))
    d = planner.decide(known, (0, 0))
    assert d.target is not None, d
    (x, y), (tx, ty) = d.subgoal, d.target
    assert x <= tx <= x + 1 and y <= ty <= y + 1 and tx != ty, d
