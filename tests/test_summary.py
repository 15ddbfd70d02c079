"""``python -m replay summary``: one trace's episodes and a corpus's table, on traces and rows made
to hold what the golden runs do not (a goal cut by its step cap, an unfinished goal, an unreadable
trace before a good one, a warning, names shorter than the column's title): the survivors of
mutation testing in replay/summary.py."""

from pathlib import Path

import msgspec

from ink.trace import EpisodeMsg, TraceWriter, read_trace
from replay.summary import corpus_summary, summarize

GOLDEN = Path(__file__).resolve().parent / "data" / "golden" / "grid-dstar.mcap"


def test_a_goal_ended_by_its_step_cap_is_finished_and_an_unended_one_is_said(tmp_path):
    records = read_trace(GOLDEN).records
    ends = [i for i, r in enumerate(records) if isinstance(r.message, EpisodeMsg) and r.message.outcome != "running"]
    assert len(ends) >= 1
    path = tmp_path / "t.mcap"
    with TraceWriter(path, visual=False) as w:
        for i, r in enumerate(records):
            m = r.message
            if i == ends[-1]:
                w.emit(msgspec.structs.replace(m, outcome="step_cap"))  # an outcome after "running" in the alphabet
                w.emit(msgspec.structs.replace(m, outcome="running", goal_index=m.goal_index + 1))  # started, never ended
                continue
            w.emit(m)
    text = summarize(read_trace(path), str(path))
    assert f"episodes: {len(ends)} finished of {len(ends) + 1} started" in text
    assert "outcome=step_cap" in text
    assert "(an episode has no end record: the run was interrupted or crashed)" in text
    whole = summarize(read_trace(GOLDEN), str(GOLDEN))
    assert "no end record" not in whole



def test_a_run_of_more_goals_than_python_caches_small_ints_for_is_not_said_unended(tmp_path):
    """300 goals, each started and ended: the counts are equal, though not the same int object."""
    end = next(r.message for r in read_trace(GOLDEN).records if isinstance(r.message, EpisodeMsg) and r.message.outcome != "running")
    path = tmp_path / "many.mcap"
    with TraceWriter(path, visual=False) as w:
        for g in range(300):
            w.emit(msgspec.structs.replace(end, outcome="running", goal_index=g))
            w.emit(msgspec.structs.replace(end, goal_index=g))
    text = summarize(read_trace(path), str(path))
    assert "episodes: 300 finished of 300 started" in text and "no end record" not in text

def row(name: str, **kw) -> dict:
    base = {"path": name, "env": "grid", "layout": "h:3:5", "planner": "dstar", "seed": 0, "started": 1,
            "finished": 1, "reached": 1, "steps": 7, "samples": 7, "warning": ""}
    return {**base, **kw}


def test_the_corpus_table_lists_every_row_aligned_with_its_warnings():
    rows = [{"path": "x", "error": "x is not an MCAP file"}, row("a"), row("b", warning="warning: b is truncated")]
    text = corpus_summary(rows, ["x", "a", "b"])
    lines = text.splitlines()
    head = lines[0]
    assert any(ln.startswith("x ") and ln.endswith("UNREADABLE: x is not an MCAP file") for ln in lines)
    a = next(ln for ln in lines if ln.startswith("a "))
    b = next(ln for ln in lines if ln.startswith("b "))
    assert a.index("grid") == head.index("env") == b.index("grid"), "short names padded to the title's width"
    assert b.endswith("  ! warning: b is truncated") and "!" not in a
    # the totals: 4 traces, 1 unreadable (4 - 3, where 4 ^ 3 is 7: a mutant's XOR agreed with 3 - 2)
    four = corpus_summary(rows + [row("c")], ["x", "a", "b", "c"])
    assert "4 traces (1 unreadable, 1 cut or " in four, four


def test_a_fall_is_listed_at_the_step_it_happened():
    """A fall ``at`` state k of an execution decided at step s happened at step s + 1 + k (a mutation
    survivor wrote s + k)."""
    from ink.trace.messages import Event, MonitorEvent, Subgoal

    import tempfile

    records = read_trace(GOLDEN).records
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "t.mcap"
        with TraceWriter(path, visual=False) as w:
            done = False
            for r in records:
                m = r.message
                if isinstance(m, Subgoal) and not done and m.step > 3:
                    m = msgspec.structs.replace(m, positions=[0.5, 0.5] * 5, events=[
                        MonitorEvent(Event.FELL, tuple(m.cell), 2), MonitorEvent(Event.RIGHTED, tuple(m.cell), 4), *m.events])
                    fell_at, done = m.step + 1 + 2, True
                w.emit(m)
        text = summarize(read_trace(path), str(path))
    assert "falls: 1, righted: 1" in text and f"step {fell_at}: fell at" in text and f"step {fell_at + 2}: righted at" in text


def test_a_corpus_row_of_a_trace_without_its_world_record_takes_the_env_from_the_config(tmp_path):
    """A run killed before its /world record: the row says the config's env and no layout (a
    mutant that read the world record first crashed on the empty list)."""
    from replay.summary import summary_task

    trace = read_trace(GOLDEN)
    path = tmp_path / "no-world.mcap"
    with TraceWriter(path, {k: v for k, v in trace.metadata.items()}, visual=False):
        pass
    row = summary_task({"path": str(path)})
    assert (row["env"], row["layout"], row["started"], row["finished"]) == ("grid", "?", 0, 0), row


def test_the_corpus_table_is_as_narrow_as_its_titles_and_cuts_long_values_to_its_columns():
    """Short trace names leave the first column the width of its title, "trace", and an env,
    layout or planner name longer than its column is cut to it, so every column stays aligned (two
    mutants widened the first column, or cut the env one character late)."""
    rows = [row("a", env="a_long_env_name", layout="a_layout_of_many_cells", planner="planner_of_many_names")]
    lines = corpus_summary(rows, ["a"]).splitlines()
    head, line = lines[0], lines[2]
    assert head.startswith("trace env ")
    for title in ("env", "layout", "planner"):  # left-aligned columns start under their titles
        assert line[head.index(title) - 1] == " " and line[head.index(title)] != " ", (title, head, line)
    assert line.split()[1:4] == ["a_long_en", "a_layout_of_", "planner_of"]


def test_a_trace_is_said_dirty_only_when_its_commit_was(tmp_path):
    """The summary's git line marks "(dirty)" for ``dirty: True`` alone (a mutant's ``<=`` marked
    "False" too: it sorts before "True")."""
    trace = read_trace(GOLDEN)
    for dirty, said in (("True", True), ("False", False)):
        meta = {**trace.metadata, "git": {"commit": "abc123", "dirty": dirty}}
        path = tmp_path / f"{dirty}.mcap"
        with TraceWriter(path, meta, visual=False) as w:
            for r in trace.records:
                w.emit(r.message)
        text = summarize(read_trace(path), str(path))
        assert "git commit abc123" in text and ("(dirty)" in text) == said, text


def test_a_group_with_no_finished_goal_has_zero_samples_per_finished_goal():
    """The per-group lines (two groups): a group whose goals all ran unfinished says 0.0, not -1.0."""
    rows = [row("a"), row("b", planner="bwts", finished=0, reached=0, samples=40)]
    text = corpus_summary(rows, ["a", "b"])
    assert "grid h:3:5 bwts: 1 traces, 0 of 1 goals reached, 0.0 samples per finished goal" in text, text
    assert "grid h:3:5 dstar: 1 traces, 1 of 1 goals reached, 7.0 samples per finished goal" in text
