"""The trace's visual channels (ink/trace/visual.py): what rerun's and Foxglove's own readers draw.

Each channel is decoded here by Protobuf's own library from the schema the file carries (an
independent decoder: InK writes them with the Foxglove SDK), and checked against the JSON channels
of the same trace: the map image against the knowledge map rebuilt from /knowledge/update, the
events against the monitor events in /subgoal, the body against the recorded states, the plotted
samples against /episode. rerun's converter is run on the file for the entities it makes."""

import shutil
import subprocess
import sys
from pathlib import Path

import msgspec
import numpy as np
import pytest

from ink.compose import compose
from ink.record import record
from ink.trace import TraceError, read_trace
from ink.trace.messages import walls_of
from ink.trace.messages import Event
from ink.trace.picture import EVENT_LEVELS, GOAL_C, PLAN_C, START_C, knowledge_image
from ink.trace.visual import BODY_C, SUBGOAL_C, TRAIL_C

protobuf = pytest.importorskip("google.protobuf")
RUN = ["env=pointenv", "env.layout=hard", "goals=3", "seed=1"]


@pytest.fixture(scope="module")
def traces(tmp_path_factory):
    d = tmp_path_factory.mktemp("visual")
    on, off = d / "on.mcap", d / "off.mcap"
    record(compose(RUN), on)
    record(compose([*RUN, "visual=false"]), off)
    return on, off


def decoded(path: Path) -> dict[str, list]:
    """topic -> [(log_time, message)] of every Protobuf channel, by the schemas in the file."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
    from mcap.reader import make_reader

    out: dict[str, list] = {}
    pool, classes = descriptor_pool.DescriptorPool(), {}
    with open(path, "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
            if channel.message_encoding != "protobuf":
                continue
            if schema.name not in classes:
                for file in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
                    try:
                        pool.Add(file)
                    except TypeError:  # already there (a shared dependency)
                        pass
                classes[schema.name] = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))
            out.setdefault(channel.topic, []).append((message.log_time, classes[schema.name].FromString(message.data)))
    return out


def test_replay_reads_the_same_run_with_and_without_them(traces):
    on, off = (read_trace(p) for p in traces)
    def enc(m):  # planning and run seconds are wall-clock time, the rest is the run
        return msgspec.json.encode(msgspec.structs.replace(m, seconds=0.0) if hasattr(m, "seconds") else m)

    assert [(r.channel, enc(r.message)) for r in on.records] == [(r.channel, enc(r.message)) for r in off.records]
    assert set(on.visual) >= {"/viz/map", "/viz/body", "/viz/events", "/viz/numbers", "/viz/scene", "/tf"}
    assert all(n > 0 for n in on.visual.values()) and off.visual == {}
    assert on.metadata["ink"]["visual"] == "on" and off.metadata["ink"]["visual"] == "off"


def test_the_map_image_is_the_knowledge_map_with_the_goal_its_plan_and_its_trail(traces):
    trace, images = read_trace(traces[0]), decoded(traces[0])["/viz/map"]
    world = trace.on("/world")[0]
    walls = walls_of(world.walls)
    time, last = images[-1]
    img = np.frombuffer(last.data, dtype=np.uint8).reshape(last.height, last.width, 3)[::-1]  # row y = cell y
    assert (last.width, last.height, last.encoding) == (walls.shape[1], walls.shape[0], "rgb8")
    state = np.zeros(walls.shape, dtype=np.int8)  # the map as of the image, from the JSON channel
    for r in trace.records:
        if r.channel == "/knowledge/update" and r.message.step * 10**9 <= time:
            x, y = r.message.cell
            state[y, x] = 2 if r.message.value == "wall" else 1
    episode = [e for e in trace.on("/episode") if e.outcome == "running"][-1]
    expected = knowledge_image(state, walls)[..., :3]
    assert tuple(img[episode.goal[1], episode.goal[0]]) == GOAL_C[:3]
    assert tuple(img[episode.start[1], episode.start[0]]) == START_C[:3]
    plan = [m.path for m in trace.on("/subgoal") if m.path and m.goal_index == episode.goal_index and m.step * 10**9 <= time][-1]
    ends = {tuple(episode.start), tuple(episode.goal)}
    assert all(tuple(img[y, x]) == PLAN_C[:3] for x, y in plan if (x, y) not in ends), "the latest plan, black"
    marked = (img == PLAN_C[:3]).all(-1) | (img == TRAIL_C).all(-1)
    marked[episode.goal[1], episode.goal[0]] = marked[episode.start[1], episode.start[0]] = True
    assert marked.sum() >= 3 and (img[~marked] == expected[~marked]).all()  # and north up: the file's rows top first


def test_every_monitor_event_is_a_log_record_at_its_level_and_step(traces):
    trace, logs = read_trace(traces[0]), decoded(traces[0])["/viz/events"]
    from foxglove.messages import LogLevel

    want = []
    for m in trace.on("/subgoal"):
        n = max(m.samples, 1)
        for e in m.events:
            if e.kind != Event.REACHED:
                want.append(((m.step + 1 + (e.at if 0 <= e.at < n else n - 1)) * 10**9, EVENT_LEVELS[e.kind], e.kind))
    assert any(k == Event.BUMP for *_, k in want)
    got = [(t, m.level, m.message) for t, m in logs if "goal" not in m.message]
    level = {"WARN": LogLevel.Warning.value, "INFO": LogLevel.Info.value, "ERROR": LogLevel.Error.value}
    assert [(t, lv) for t, lv, _ in got] == [(t, level[lv]) for t, lv, _ in want]
    assert all(text.startswith({Event.BUMP: "bump"}.get(k, "")) for (_, _, text), (*_, k) in zip(got, want))


def test_the_body_is_the_recorded_state_at_its_time_and_the_subgoal_follows(traces):
    trace, clouds = read_trace(traces[0]), decoded(traces[0])["/viz/body"]
    states = {}
    for m in trace.on("/subgoal"):
        p = np.asarray(m.positions).reshape(-1, 2)
        for i, xy in enumerate(p):
            states[m.step + 1 + i] = (xy, m)
    assert len(clouds) >= 3
    for t, c in clouds:
        assert c.point_stride == 16 and [f.name for f in c.fields] == ["x", "y", "z", "red", "green", "blue", "alpha"]
        data = np.frombuffer(c.data, dtype=[("xyz", "<f4", (3,)), ("rgba", "u1", (4,))])
        xy, m = states[t // 10**9]
        assert np.allclose(data["xyz"][0, :2], xy, atol=1e-4), "the body: the state at the frame's step"
        size = trace.on("/world")[0].scale / trace.on("/world")[0].resolution
        aim = (np.asarray(m.target) if m.target else np.asarray(m.cell) + 0.5) * size + trace.on("/world")[0].origin
        assert np.allclose(data["xyz"][1, :2], aim, atol=1e-4), "the subgoal it drove to"
        assert [tuple(x[:3]) for x in data["rgba"]] == [BODY_C, SUBGOAL_C]


def test_the_plotted_samples_per_goal_are_the_episodes(traces):
    trace, numbers = read_trace(traces[0]), decoded(traces[0])["/viz/numbers"]
    ends = [e for e in trace.on("/episode") if e.outcome != "running"]
    got = [(m.goal, m.samples_per_goal) for _, m in numbers if m.HasField("samples_per_goal")]
    assert got == [(e.goal_index, e.samples) for e in ends]


def test_rerun_draws_them_with_its_own_importer(traces, tmp_path):
    """`rerun mcap convert` (rerun's MCAP importer, no InK code): an Image, Points3D, a TextLog and
    a Transform3D, on the time line of the steps (log time: a step a second)."""
    rerun = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")
    if rerun is None:
        pytest.skip("the rerun CLI (rerun-sdk) is not installed")
    rrd = tmp_path / "run.rrd"
    subprocess.run([rerun, "mcap", "convert", str(traces[0]), "-o", str(rrd)], check=True, capture_output=True, timeout=120)
    printed = subprocess.run([rerun, "rrd", "print", str(rrd)], check=True, capture_output=True, text=True, timeout=120).stdout
    entities = {}
    for line in printed.splitlines():
        if " - data columns: [" in line:
            entity, columns = line.split(" - ", 2)[1:]
            entities.setdefault(entity.strip(), set()).update(columns.split("[", 1)[1].rstrip("]").split())
    assert {"Image:buffer", "Image:format"} <= entities["/viz/map"]
    assert "Points3D:positions" in entities["/viz/body"] and "Points3D:colors" in entities["/viz/body"]
    assert {"TextLog:text", "TextLog:level"} <= entities["/viz/events"]
    assert "Transform3D:child_frame" in entities["/tf"]
    assert "ink.Numbers:message" in entities["/viz/numbers"]


def test_repair_writes_them_anew_and_a_wrong_schema_on_a_visual_topic_is_refused(traces, tmp_path):
    from replay.repair import write_copy  # what `replay repair` writes of a damaged trace

    out = tmp_path / "copy.mcap"
    write_copy(read_trace(traces[0]), out, "test")
    assert read_trace(out).visual == read_trace(traces[0]).visual
    plain = tmp_path / "plain.mcap"
    write_copy(read_trace(traces[1]), plain, "test")
    assert read_trace(plain).visual == {}

    import foxglove
    from foxglove.channels import LogChannel
    from foxglove.messages import Log

    from ink.trace import TraceWriter

    bad = tmp_path / "bad.mcap"
    with TraceWriter(bad, visual=False) as w:
        for r in read_trace(traces[1]).records[:3]:
            w.emit(r.message)
        LogChannel("/viz/map", context=w._context).log(Log(message="not an image"), log_time=0)
    with pytest.raises(TraceError, match="/viz/map.*foxglove.Log.*foxglove.RawImage"):
        read_trace(bad)
    assert foxglove  # the SDK wrote the hostile channel


def test_the_visual_channels_messages_count_toward_the_readers_bound(traces, monkeypatch):
    """A reader takes at most MAX_MESSAGES messages, the visual ones too (it skips their content,
    not their count): a trace within the bound by its JSON channels alone is refused."""
    import ink.trace.mcap_io as io

    whole = read_trace(traces[0])
    monkeypatch.setattr(io, "MAX_MESSAGES", len(whole.records) + 1)
    with pytest.raises(TraceError, match="messages, the most a reader takes"):
        read_trace(traces[0])
    assert len(read_trace(traces[1]).records) == len(whole.records)  # the same run without them: read
