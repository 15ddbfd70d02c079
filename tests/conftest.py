"""Fixtures more than one test file uses."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture
def half_cut_trace(tmp_path: Path) -> Path:
    """A 20-goal point-env trace (scripted low level) cut at half its bytes, as a kill or a partial
    copy leaves it: some goals finished, one cut off."""
    from ink.compose import compose
    from ink.record import record

    trace = tmp_path / "t.mcap"
    # the cell rule: its symbolic re-run repeats the recorded steps exactly (under the point envs'
    # default polyline subgoals a straight move in the env may end in a bump near a wall that the
    # abstraction's crossing of known-free cells never makes)
    record(compose(["env=pointenv", "env.layout=hard", "goals=20", "lowlevel=scripted", "planner.subgoals=cell",
                    "env.executor.handover=0"]), trace)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(trace.read_bytes()[:trace.stat().st_size // 2])
    return cut


def _chunk_spans(path: Path) -> list[tuple[int, int]]:
    """Where each chunk record of an MCAP file starts and ends (byte offsets)."""
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    spans, at = [], 0
    with open(path, "rb") as f:
        for rec in StreamReader(f, emit_chunks=True).records:
            if isinstance(rec, Chunk):
                spans.append((at, f.tell()))
            at = f.tell()
    return spans


@pytest.fixture
def chunk_spans():
    """``chunk_spans(path)``: the (start, end) byte offsets of each chunk record of an MCAP file."""
    return _chunk_spans
