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
    record(compose(["env=pointenv", "env.layout=hard", "goals=20", "lowlevel=scripted"]), trace)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(trace.read_bytes()[:trace.stat().st_size // 2])
    return cut
