"""The golden corpus (tests/golden.py) reproduces message for message: every env x planner family
re-executed from its committed trace alone gives the recorded stream (wall-clock seconds aside)."""

import importlib.util
from pathlib import Path

import pytest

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
