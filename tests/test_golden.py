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
    assert report.identical and report.old > 5, report.text()
