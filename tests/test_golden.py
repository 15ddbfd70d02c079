"""The golden corpus (tests/golden.py) reproduces message for message: every env x planner family
re-executed from its committed trace alone gives the recorded stream (wall-clock seconds aside)."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from ink.trace import Subgoal
from replay.reproduce import reproduce

_spec = importlib.util.spec_from_file_location("golden", Path(__file__).with_name("golden.py"))
golden = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(golden)
CORPUS, DATA = golden.CORPUS, golden.DATA


def test_the_corpus_is_complete():
    assert sorted(p.stem for p in DATA.glob("*.mcap")) == sorted(CORPUS), "re-record with: python tests/golden.py"


@pytest.mark.parametrize("name", list(CORPUS))
def test_a_golden_trace_reproduces_identically(name):
    report = reproduce(DATA / f"{name}.mcap")
    if not report.identical and _last_digits_on_another_cpu(name, report):
        pytest.skip(f"recorded on another kind of CPU; identical up to message {report.first['index']}, where "
                    f"{report.first['field']} differs in its last digits ({report.first['recorded_value']} vs "
                    f"{report.first['new_value']}): re-record on this kind with python tests/golden.py {name}")
    assert report.identical and report.old > 5, report.text()


def _last_digits_on_another_cpu(name: str, report) -> bool:
    """The one divergence a CPU of another vector extension may cause (a policy's inference rounds
    otherwise): the trace recorded another CPU, every message before the first divergence is
    identical, and there a float differs by rounding only (1e-4 relative). Any other divergence fails."""
    from ink.trace import read_trace
    from ink.versions import machine_change

    f = report.first
    if f is None or not machine_change(read_trace(DATA / f"{name}.mcap").metadata.get("machine", {})):
        return False
    a, b = f["recorded_value"], f["new_value"]
    return (isinstance(a, float) and isinstance(b, float) and f["index"] > 1
            and abs(a - b) <= 1e-4 * max(1.0, abs(a), abs(b)))


@pytest.mark.parametrize("name", ["pointenv-dstar", "pointenv-scripted-dstar", "pointmaze-dstar", "antmaze-dstar"])
def test_the_closed_loop_re_run_with_the_low_level_is_the_recording_goal_by_goal(name):
    """``compare --lowlevel``'s baseline, the recorded planner re-run in the real env, is the run
    that happened: each goal's steps, samples and every subgoal's positions as recorded (the body
    goes on between goals as in the run; a reset there changed goals 1 and 2 of pointenv-dstar,
    128 and 36 samples against the recorded 127 and 35)."""
    from replay.compare import closed_loop
    from replay.rebuild import load

    rec = load(DATA / f"{name}.mcap")
    messages: dict = {}
    rows = closed_loop(rec, rec.planner_name, [], lowlevel=True, messages=messages)
    assert [r.goal_index for r in rows] == [ep.goal_index for ep in rec.finished]
    for ep, row in zip(rec.finished, rows):
        assert (row.steps, row.samples) == (ep.end.steps, ep.end.samples), (ep.goal_index, row)
        rerun = [m for m in messages[ep.goal_index] if isinstance(m, Subgoal)]
        assert len(rerun) == len(ep.decisions)
        for a, b in zip(rerun, ep.decisions):
            assert a.cell == b.cell and np.allclose(a.positions, b.positions), (ep.goal_index, a.index)
