import dataclasses
from pathlib import Path

import pytest

from ink.trace import (MESSAGE_TYPES, BeliefSize, EpisodeMsg, KnowledgeUpdate, LowLevelState, MonitorEventMsg,
                       Subgoal, TraceError, TraceWriter, json_schema, read_trace)



def sample_messages():
    return [
        EpisodeMsg(0, [0, 0], [9, 9], "running", 0, 0, 0.0, 0, [10, 10]),
        Subgoal(0, [0, 1], "dstar"),
        BeliefSize(0, 80, "bwts"),
        LowLevelState(1, [0.0, 1.0], [0, 1], orientation=[1.0, 0.0, 0.0, 0.0], joints=[0.1] * 8),
        MonitorEventMsg(1, "bump", [0, 2]),
        KnowledgeUpdate(1, [0, 2], "wall"),
        LowLevelState(2, [0.5, 1.5], [0, 1]),
        EpisodeMsg(2, [0, 0], [9, 9], "reached", 2, 2, 0.25, 0, [10, 10]),
    ]


def test_every_message_round_trips(tmp_path):
    path = tmp_path / "t.mcap"
    msgs = sample_messages()
    with TraceWriter(path, {"config": {"yaml": "a: 1"}}) as w:
        for m in msgs:
            w.emit(m)
    trace = read_trace(path)
    assert not trace.truncated
    assert [r.message for r in trace.records] == msgs
    assert trace.metadata["config"] == {"yaml": "a: 1"}
    assert {type(m) for m in msgs} == set(MESSAGE_TYPES)


def test_messages_validate_against_their_schemas_and_wrong_ones_do_not():
    """An independent validator (jsonschema) accepts every message as written and rejects a wrong type."""
    import jsonschema

    for m in sample_messages():
        jsonschema.validate(dataclasses.asdict(m), json_schema(type(m)))
    bad = dataclasses.asdict(LowLevelState(1, [0.0, 1.0], [0, 1]))
    for broken in ({**bad, "position": ["x", 1.0]}, {k: v for k, v in bad.items() if k != "cell"}):
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(broken, json_schema(LowLevelState))


def test_truncated_trace_is_recovered(tmp_path):
    path = tmp_path / "t.mcap"
    w = TraceWriter(path, chunk_size=512, flush_every=16)
    for i in range(400):
        w.emit(LowLevelState(i, [float(i), 0.0], [i % 10, 0]))
    w.close()
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])  # a crash mid-file: no footer, half a chunk
    trace = read_trace(cut)
    assert trace.truncated
    steps = [m.step for m in trace.on("/lowlevel/state")]
    assert len(steps) > 50 and steps == list(range(len(steps)))


def test_foreign_and_missing_files_give_clear_errors(tmp_path):
    bad = tmp_path / "x.mcap"
    bad.write_text("hello, not mcap")
    with pytest.raises(TraceError, match="not an MCAP file"):
        read_trace(bad)
    with pytest.raises(TraceError, match="no trace file"):
        read_trace(tmp_path / "missing.mcap")


def test_run_writes_trace_and_latest(tmp_path):
    from ink import run as ink_run
    from ink.build import compose

    cfg = compose(["planner=dstar", "env=grid", "env.world=h:4:7", f"logs_dir={tmp_path}/logs"])
    trace_path = tmp_path / "run" / "trace.mcap"
    run, results = ink_run.record(cfg, trace_path)
    summary = ink_run.summary(run, results)
    latest = ink_run.publish(trace_path, Path(cfg.logs_dir))
    assert summary["outcome"] == "reached"
    trace = read_trace(latest)
    end = [m for m in trace.on("/episode") if m.outcome != "running"]
    assert len(end) == 1 and end[0].steps == summary["steps"]
    # D* up-first in h:4:7: 18 moves + 7 bumps into row 4
    assert summary["steps"] == 25
    assert len(trace.on("/monitor/event")) == summary["steps"]
    assert sum(m.kind == "bump" for m in trace.on("/monitor/event")) == 7
    walls = [tuple(m.cell) for m in trace.on("/knowledge/update") if m.value == "wall"]
    assert walls == [(x, 4) for x in range(7)]
    assert "planner" in trace.metadata["config"]["yaml"] and "numpy" in trace.metadata["versions"]
    sub = trace.on("/subgoal")
    assert [s.from_cell for s in sub][0] == [0, 0] and all(s.work > 0 for s in sub[:1])


def test_unreachable_goal_is_a_clear_error(tmp_path):
    from ink.build import build, compose
    from ink.envs.layouts import LayoutError

    mapfile = tmp_path / "m.txt"
    mapfile.write_text("..#.\n..#.\n..#.\n")
    with pytest.raises(LayoutError, match="unreachable"):
        build(compose([f"env.map_file={mapfile}", "env.start=[0,0]", "env.goal=[3,2]"]))
