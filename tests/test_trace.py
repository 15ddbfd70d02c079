from pathlib import Path

import msgspec
import numpy as np
import pytest

from ink.trace import (MESSAGE_TYPES, SCHEMA_VERSION, EpisodeMsg, KnowledgeUpdate, MonitorEvent, Subgoal, TraceError,
                       TraceWriter, WorldMsg, json_schema, read_trace)


def sample_messages():
    return [
        WorldMsg(0, "grid", "h:3:5", ["..", "#."], ["..", "#."], 1.0, [0.0, 0.0], 1, [0, 0], [1, 1]),
        EpisodeMsg(0, [0, 0], [9, 9], "running", 0, 0, 0.0, 0, [10, 10]),
        KnowledgeUpdate(0, [0, 0], "free"),
        Subgoal(0, 0, 0, [0, 0], [0, 1], "dstar", 0.001, [0, 0], [MonitorEvent("bump", (0, 1))], [0.0, 0.0],
                expected_cost=18.0, work=12, path=[[0, 0], [0, 1], [0, 2]]),
        KnowledgeUpdate(1, [0, 1], "wall"),
        Subgoal(1, 0, 1, [0, 0], [1, 0], "bwts", 0.002, [1, 0], [MonitorEvent("reached", (1, 0))], [1.0, 0.0, 1.5, 0.0],
                belief_size=80, orientation=[1.0, 0.0, 0.0, 0.0] * 2, joints=[0.1] * 16, strategy="goal/left"),
        EpisodeMsg(3, [0, 0], [9, 9], "reached", 2, 3, 0.25, 0, [10, 10], "ok"),
    ]


def write(path, msgs, **kw):
    with TraceWriter(path, {"config": {"yaml": "a: 1"}}, **kw) as w:
        for m in msgs:
            w.emit(m)


def test_every_message_round_trips_in_emission_order(tmp_path):
    path = tmp_path / "t.mcap"
    msgs = sample_messages()
    write(path, msgs)
    trace = read_trace(path)
    assert not trace.truncated and not trace.warning
    assert [r.message for r in trace.records] == msgs
    assert [r.seq for r in trace.records] == list(range(len(msgs)))
    assert trace.metadata["config"] == {"yaml": "a: 1"}
    assert trace.metadata["ink"]["schema_version"] == str(SCHEMA_VERSION)
    assert {type(m) for m in msgs} == set(MESSAGE_TYPES)


def test_messages_validate_against_their_schemas_and_wrong_ones_do_not():
    """An independent validator (jsonschema) accepts every message as written and rejects a wrong one."""
    import jsonschema

    def as_written(m):
        return msgspec.json.decode(msgspec.json.encode(m))

    for m in sample_messages():
        jsonschema.validate(as_written(m), json_schema(type(m)))
    good = as_written(sample_messages()[3])
    for broken in ({**good, "positions": ["x"]}, {k: v for k, v in good.items() if k != "cell"}, {**good, "extra": 1},
                   {**good, "events": [["bumped", [0, 1]]]}):  # an event kind that does not exist
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(broken, json_schema(Subgoal))


def _raw_mcap(path, topic="/subgoal", payload=b'{"step": 1}', profile="ink", version=str(SCHEMA_VERSION)):
    from mcap.writer import Writer

    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile=profile, library="another tool")
        if version is not None:
            w.add_metadata("ink", {"schema_version": version})
        sid = w.register_schema("X", "jsonschema", b"{}")
        cid = w.register_channel(topic, "json", sid)
        w.add_message(cid, 1, payload, 1)
        w.finish()


def test_decoding_is_strict_and_versions_are_checked(tmp_path):
    p = tmp_path / "x.mcap"
    _raw_mcap(p, "/knowledge/update", b'{"step": 1, "cell": [0, 0], "value": "wall", "colour": "red"}')
    with pytest.raises(TraceError, match="unknown field `colour`"):
        read_trace(p)
    _raw_mcap(p, "/knowledge/update", b'{"step": 1, "cell": [0, 0]}')
    with pytest.raises(TraceError, match="missing required field `value`"):
        read_trace(p)
    _raw_mcap(p, version=str(SCHEMA_VERSION + 1))
    with pytest.raises(TraceError, match="newer than this InK"):
        read_trace(p)
    _raw_mcap(p, version="1")
    with pytest.raises(TraceError, match="re-record the run"):
        read_trace(p)


def test_foreign_garbage_and_missing_files_give_clear_errors(tmp_path):
    bad = tmp_path / "x.mcap"
    bad.write_text("hello, not mcap")
    with pytest.raises(TraceError, match="not an MCAP file"):
        read_trace(bad)
    with pytest.raises(TraceError, match="no trace file"):
        read_trace(tmp_path / "missing.mcap")
    from ink.trace.mcap_io import MAGIC

    bad.write_bytes(MAGIC + np.random.default_rng(0).bytes(4000))
    with pytest.raises(TraceError, match="not a valid MCAP file"):
        read_trace(bad)
    other = tmp_path / "other.mcap"  # a valid MCAP file from another tool
    _raw_mcap(other, "/camera/image", b"{}", profile="ros2", version=None)
    with pytest.raises(TraceError, match="not an InK"):
        read_trace(other)
    rng = np.random.default_rng(1)
    for _ in range(20):  # random bytes never crash the reader
        bad.write_bytes(rng.bytes(int(rng.integers(1, 3000))))
        with pytest.raises(TraceError):
            read_trace(bad)


def test_a_trace_cut_anywhere_gives_a_prefix_of_its_messages(tmp_path):
    path = tmp_path / "t.mcap"
    msgs = [KnowledgeUpdate(i, [i % 10, i // 10], "free") for i in range(3000)]
    write(path, msgs, chunk_size=2048)
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    rng = np.random.default_rng(0)
    recovered = []
    for offset in sorted(int(o) for o in rng.integers(200, len(data) - 1, 40)):
        cut.write_bytes(data[:offset])
        trace = read_trace(cut)  # never raises on a truncated InK trace
        got = [r.message for r in trace.records]
        assert got == msgs[:len(got)], "a prefix, in order"
        assert trace.truncated and "recovered" in trace.warning and "unpack" not in trace.warning
        recovered.append(len(got))
    assert recovered == sorted(recovered) and recovered[-1] > 2500


def test_every_chunk_has_its_message_indexes(tmp_path):
    """Indexed readers (the TypeScript @mcap/core under Foxglove) need each chunk's message indexes:
    one per channel in the chunk, one entry per message, pointing at that message."""
    import struct

    from mcap.records import Chunk, ChunkIndex, MessageIndex
    from mcap.stream_reader import StreamReader, get_chunk_data_stream

    path = tmp_path / "t.mcap"
    msgs = sample_messages() * 300
    write(path, msgs, chunk_size=4096)
    chunks, indexes, chunk_index = [], {}, []
    with open(path, "rb") as f:
        for rec in StreamReader(f, emit_chunks=True).records:
            if isinstance(rec, Chunk):
                chunks.append(rec)
            elif isinstance(rec, MessageIndex):
                indexes.setdefault(len(chunks) - 1, []).append(rec)
            elif isinstance(rec, ChunkIndex):
                chunk_index.append(rec)
    assert len(chunks) > 5 and len(chunk_index) == len(chunks)
    total = 0
    for i, chunk in enumerate(chunks):
        stream, size = get_chunk_data_stream(chunk)
        data = stream.read(size)
        per_channel: dict[int, int] = {}
        at = 0
        while at < len(data):  # the messages in the chunk, by channel
            op, length = struct.unpack_from("<BQ", data, at)
            if op == 0x05:
                channel = struct.unpack_from("<H", data, at + 9)[0]
                per_channel[channel] = per_channel.get(channel, 0) + 1
            at += 9 + length
        got = {ix.channel_id: ix for ix in indexes.get(i, [])}
        assert set(got) == set(per_channel), f"chunk {i}: message indexes for {sorted(got)}, messages on {sorted(per_channel)}"
        for channel, ix in got.items():
            assert len(ix.records) == per_channel[channel]
            for log_time, offset in ix.records:
                op, _, ch, _, t = struct.unpack_from("<BQHIQ", data, offset)
                assert (op, ch, t) == (0x05, channel, log_time)
        assert set(chunk_index[i].message_index_offsets) == set(per_channel)
        total += sum(per_channel.values())
    visual = read_trace(path).visual  # the visual channels' messages (ink.trace.visual) are indexed too
    assert visual and total == len(msgs) + sum(visual.values())


def test_sigkill_loses_at_most_the_last_flush_interval(tmp_path):
    """A hard kill mid-run: the file on disk already holds what was emitted up to ``flush_seconds``
    ago, also when the run then emits nothing for a while (a long planning step)."""
    import time

    path = tmp_path / "t.mcap"
    w = TraceWriter(path, flush_seconds=0.2)
    w.emit(sample_messages()[0])  # /world: on disk at once
    snapshot = tmp_path / "killed.mcap"
    snapshot.write_bytes(path.read_bytes())
    assert [type(r.message).__name__ for r in read_trace(snapshot).records] == ["WorldMsg"]
    for i in range(200):
        w.emit(KnowledgeUpdate(i, [0, 0], "free"))
    before, deadline = path.stat().st_size, time.time() + 30
    while path.stat().st_size == before and time.time() < deadline:  # no message: the writer's own thread
        time.sleep(0.05)  # flushes the 200 (0.2 s after them; a loaded machine may take longer) ...
    time.sleep(0.1)  # ... in one go (its records written together)
    snapshot.write_bytes(path.read_bytes())  # what a SIGKILL now would leave
    w.close()
    trace = read_trace(snapshot)
    assert trace.truncated and [r.message.step for r in trace.records[1:]] == list(range(200))


def test_a_cut_inside_a_chunk_recovers_its_whole_compressed_blocks(tmp_path):
    # one 2 MiB chunk after /world's: zstd compresses it in blocks of 128 KiB, and a cut keeps the
    # messages of the blocks before it (a block the cut goes through is lost: the format's limit)
    path = tmp_path / "t.mcap"
    many = [sample_messages()[0]] + [KnowledgeUpdate(i, [i % 10, i // 10 % 10], "free") for i in range(20000)]
    with TraceWriter(path, {"config": {"yaml": "a: 1"}}, flush_seconds=60, chunk_size=1 << 21) as w:
        for m in many:
            w.emit(m)
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    got = []
    for frac in (0.1, 0.2, 0.3):
        cut.write_bytes(data[:int(len(data) * frac)])
        trace = read_trace(cut)
        now = [r.message for r in trace.records]
        assert now == many[:len(now)] and len(now) > len(got), frac  # a prefix, longer the later the cut
        assert trace.metadata["config"] == {"yaml": "a: 1"} and "the chunk it cut" in trace.warning
        assert "the file ends in the middle of a record" in trace.warning
        got = now
    assert len(got) > 10000


def test_run_writes_a_self_contained_trace_and_latest(tmp_path):
    from ink import record as ink_run
    from ink.compose import compose

    cfg = compose(["planner=dstar", "env=grid", "env.world=h:4:7", f"logs_dir={tmp_path}/logs"])
    trace_path = tmp_path / "run" / "trace.mcap"
    run, results = ink_run.record(cfg, trace_path)
    summary = ink_run.summary(run, results)
    latest = ink_run.publish(trace_path, Path(cfg.logs_dir))
    assert summary["outcome"] == "reached"
    trace = read_trace(latest)
    (world,) = trace.on("/world")
    assert world.walls[::-1][4] == "#######.##" and world.start == [0, 0] and world.goal == [9, 9]
    end = [m for m in trace.on("/episode") if m.outcome != "running"]
    assert len(end) == 1 and end[0].steps == summary["steps"]
    steps = trace.on("/subgoal")
    # D* up-first in h:4:7: 18 moves + 7 bumps into row 4
    assert summary["steps"] == 25 == len(steps) and [s.index for s in steps] == list(range(25))
    assert sum(e.kind == "bump" for s in steps for e in s.events) == 7
    walls = [tuple(m.cell) for m in trace.on("/knowledge/update") if m.value == "wall"]
    assert walls == [(x, 4) for x in range(7)]
    assert steps[0].from_cell == [0, 0] and steps[0].work > 0 and steps[0].path[0] == [0, 0]
    assert "planner" in trace.metadata["config"]["yaml"] and "numpy" in trace.metadata["versions"]


def test_unreachable_goal_is_a_clear_error(tmp_path):
    from ink.build import build
    from ink.compose import compose
    from ink.envs.layouts import LayoutError

    mapfile = tmp_path / "m.txt"
    mapfile.write_text("..#.\n..#.\n..#.\n")
    with pytest.raises(LayoutError, match="unreachable"):
        build(compose([f"env.map_file={mapfile}", "env.start=[0,0]", "env.goal=[3,2]"]))


def test_the_agent_loop_and_the_factory_do_not_import_mcap_or_torch():
    import subprocess
    import sys

    code = ("import sys, ink.loop.agent, ink.build, ink.planners.bwts, ink.planners.dstar; "
            "print(sorted(m for m in ('mcap', 'torch') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "[]", out.stdout + out.stderr


def test_a_body_that_is_not_json_in_a_sound_chunk_is_named(tmp_path):
    """A chunk that passes its CRC but holds a message body that is not JSON: the message is
    named, not taken for the end of a truncated file."""
    p = tmp_path / "x.mcap"
    _raw_mcap(p, "/knowledge/update", b'{"step": 1, "cell": [0, ')
    with pytest.raises(TraceError, match=r"message 0 on /knowledge/update is not JSON"):
        read_trace(p)
    _raw_mcap(p, version="three")
    with pytest.raises(TraceError, match=r"schema version 'three' is not a number"):
        read_trace(p)


def test_write_errors_are_put_in_words():
    from ink.trace.mcap_io import _reason

    assert _reason("IOError: No space left on device (os error 28)") == "disk full"
    assert _reason("OSError: permission denied: /logs/x.mcap") == "write failed (permission denied: /logs/x.mcap)"
    assert _reason("boom") == "write failed (boom)"  # a message without 'kind: ' is kept whole


def test_a_cut_inside_a_chunks_header_gives_the_messages_before_it(tmp_path, chunk_spans):
    """Cut at every byte of a chunk record's header (opcode, lengths, times, CRC, compression name):
    the reader never fails and gives exactly the messages of the chunks before."""
    path = tmp_path / "t.mcap"
    msgs = [KnowledgeUpdate(i, [i % 10, i // 10], "free") for i in range(600)]
    write(path, msgs, chunk_size=2048)
    data, spans = path.read_bytes(), chunk_spans(path)
    lo, _ = spans[2]
    before = len(read_trace(path).records)  # the whole file
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:lo])
    n_before = len(read_trace(cut).records)
    assert 0 < n_before < before
    for k in range(1, 1 + 8 + 8 + 8 + 8 + 4 + 4 + 4 + 8 + 2):  # up to a little way into the compressed records
        cut.write_bytes(data[:lo + k])
        trace = read_trace(cut)
        assert trace.truncated and "recovered" in trace.warning, k
        assert len(trace.records) == n_before and trace.from_cut_chunk == 0, k


def test_a_chunks_records_cut_inside_a_record_are_not_whole(tmp_path, chunk_spans):
    """The records of one chunk, cut at every byte: the whole records before the cut come back, and
    the stream is reported not whole (a record's length running past the data included)."""
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader, get_chunk_data_stream

    from ink.trace.mcap_io import _chunk_records

    path = tmp_path / "t.mcap"
    write(path, [KnowledgeUpdate(i, [i % 10, 0], "free") for i in range(5)], chunk_size=1 << 20)
    with open(path, "rb") as f:
        chunk = [r for r in StreamReader(f, emit_chunks=True).records if isinstance(r, Chunk)][-1]
    data = get_chunk_data_stream(chunk, validate_crc=True)[0].read(chunk.uncompressed_size)
    records, whole = _chunk_records(data)
    assert whole and len(records) >= 5
    ends, at = [], 0
    for _ in records:  # every record: opcode (1), length (8), body
        at += 9 + int.from_bytes(data[at + 1:at + 9], "little")
        ends.append(at)
    assert ends[-1] == len(data)
    for k in range(len(data)):
        got, whole = _chunk_records(data[:k])
        assert whole == (k == 0 or k in ends), k
        assert len(got) == sum(e <= k for e in ends), k


def test_an_event_with_an_extra_element_is_refused_and_omitted_fields_take_their_defaults():
    """MonitorEvent is an array ``[kind, cell]``: a third element is an unknown field, refused like
    an unknown key anywhere else. An /episode record written without its optional fields (an older
    writer) reads with the schema's defaults: no samples, no seconds, goal 0."""
    from ink.trace import EpisodeMsg

    assert msgspec.json.decode(b'["bump", [0, 1]]', type=MonitorEvent) == MonitorEvent("bump", (0, 1))
    with pytest.raises(msgspec.ValidationError):
        msgspec.json.decode(b'["bump", [0, 1], "extra"]', type=MonitorEvent)
    ep = msgspec.json.decode(b'{"step": 0, "start": [0, 0], "goal": [1, 1], "outcome": "running", "steps": 0}',
                             type=EpisodeMsg)
    assert (ep.samples, ep.seconds, ep.goal_index, ep.grid_shape, ep.message) == (0, 0.0, 0, None, "")
