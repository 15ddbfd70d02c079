"""Every output file is whole or absent (issue 46, item 1): rows, plots, views, repaired and
re-run traces, datasets. On a full disk each writer is one line naming the file, exit 6, and leaves
neither a partial file nor its temporary one; ``repair`` and ``reproduce --trace-out`` read back
what they wrote before they call it written."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from ink.loop.outcome import EXIT_TRACE
from ink.output import OutputError, atomic, write_text
from tests.test_trust import _tmpfs

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = ROOT / "tests" / "data" / "golden"


def test_atomic_renames_whole_and_leaves_nothing_when_the_block_fails(tmp_path):
    target = tmp_path / "rows.json"
    write_text(target, "old")
    with pytest.raises(KeyError):
        with atomic(target) as tmp:
            tmp.write_text("half of the new")
            raise KeyError("the writer's own failure")
    assert target.read_text() == "old" and list(tmp_path.iterdir()) == [target]
    with atomic(target) as tmp:
        tmp.write_text("new")
        assert target.read_text() == "old"  # not in place until whole
    assert target.read_text() == "new" and list(tmp_path.iterdir()) == [target]


def test_a_failed_write_is_an_output_error_naming_the_file(tmp_path):
    with pytest.raises(OutputError, match=r"cannot write .*missing.*rows.json"):
        write_text(tmp_path / "missing" / "rows.json", "x")


@pytest.fixture
def full_disk(tmp_path):
    """A 300 kB file system with about 4 kB free."""
    disk = tmp_path / "disk"
    if not _tmpfs(disk, "300k"):
        pytest.skip("no tmpfs mount here (not root); the unit tests above cover atomic()")
    subprocess.run(["dd", "if=/dev/zero", f"of={disk / 'fill'}", "bs=1k", "count=294"], capture_output=True)
    yield disk
    subprocess.run(["umount", str(disk)], capture_output=True)


def test_every_writer_on_a_full_disk_is_one_line_exit_6_and_leaves_no_file(full_disk, tmp_path, half_cut_trace):
    g = GOLDEN / "grid-dstar.mcap"
    env = {**os.environ, "MINARI_DATASETS_PATH": str(full_disk / "minari")}
    for name, args in (("rep.mcap", ["repair", str(half_cut_trace)]),
                       ("rows.json", ["compare", str(g), "--planners", "dstar"]),
                       ("x.png", ["compare", str(g), "--planners", "dstar"]),
                       ("out.rrd", ["view", str(g)]),
                       ("re.mcap", ["reproduce", str(g)])):
        flag = {"rep.mcap": "--out", "rows.json": "--out", "x.png": "--plot", "out.rrd": "--save",
                "re.mcap": "--trace-out"}[name]
        res = subprocess.run([sys.executable, "-m", "replay", *args, flag, str(full_disk / name)], cwd=ROOT, env=env,
                             capture_output=True, text=True, timeout=120)
        assert res.returncode == EXIT_TRACE, (name, res.returncode, res.stdout[-500:], res.stderr[-1500:])
        errors = [ln for ln in res.stderr.splitlines() if ln.startswith("error:")]
        assert len(errors) == 1 and str(full_disk / name) in errors[0] and "Traceback" not in res.stderr, res.stderr
        assert "complete and indexed" not in res.stdout  # repair: before, it said so of a 1-message file
        assert sorted(p.name for p in full_disk.iterdir() if p.name != "minari") == ["fill"], (name, list(full_disk.iterdir()))


# -- datasets published atomically (issue 46, item 2) ----------------------------------------------


def _export(env: dict, dataset_id: str, *traces: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "replay", "export", *map(str, traces), "--minari", dataset_id],
                            cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _loads(env: dict, dataset_id: str) -> str:
    """What ``minari.load_dataset`` says of the id, in a process with that datasets root."""
    code = (f"import minari\ntry:\n d = minari.load_dataset({dataset_id!r})\n print('whole', d.total_episodes)\n"
            "except Exception as e:\n print('refused', type(e).__name__)")
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120).stdout.strip()


def test_two_exports_of_one_id_at_once_leave_one_whole_dataset_and_one_line(tmp_path):
    env = {**os.environ, "MINARI_DATASETS_PATH": str(tmp_path / "minari")}
    trace = GOLDEN / "pointenv-scripted-dstar.mcap"
    a, b = _export(env, "race/p-v0", trace), _export(env, "race/p-v0", trace)
    outs = [(p.wait(timeout=300), *p.communicate()) for p in (a, b)]
    codes = sorted(code for code, _, _ in outs)
    assert codes == [0, 2], outs  # before: both exit 1 with tracebacks, and no dataset left
    loser = next(err for code, _, err in outs if code == 2)
    assert "exists" in loser and "another export is writing it" in loser and "Traceback" not in loser, loser
    assert _loads(env, "race/p-v0") == "whole 4"
    assert not list((tmp_path / "minari").glob(".ink-export-*"))  # the private roots are gone


def test_a_killed_export_leaves_nothing_that_loads_and_the_next_export_takes_the_id_over(tmp_path):
    import signal
    import time

    from replay.export import CLAIM

    env = {**os.environ, "MINARI_DATASETS_PATH": str(tmp_path / "minari")}
    traces = [GOLDEN / "pointenv-scripted-dstar.mcap"] * 6
    claim = tmp_path / "minari" / "sig" / f"p-v0" / CLAIM
    p = _export(env, "sig/p-v0", *traces)
    deadline = time.time() + 120
    while not (tmp_path / "minari" / ".ink-export-" f"{p.pid}" / "sig" / "p-v0").exists() and time.time() < deadline:
        time.sleep(0.02)  # killed once the dataset is being built (before: a partial dataset that loads as whole)
    p.send_signal(signal.SIGKILL)
    p.wait(timeout=60)
    assert claim.is_file()
    assert _loads(env, "sig/p-v0").startswith("refused")
    again = _export(env, "sig/p-v0", traces[0])
    assert again.wait(timeout=300) == 0, again.communicate()
    assert _loads(env, "sig/p-v0") == "whole 4"
    assert not list((tmp_path / "minari").glob(".ink-export-*"))  # the killed export's private root removed too


def test_the_claim_is_an_exclusive_create_and_a_dead_exporters_claim_is_taken_over(tmp_path):
    from replay.export import CLAIM, ExportError, _claim, _stale_claim

    path = tmp_path / "ns" / "x-v0"
    _claim(path, "ns/x-v0")
    with pytest.raises(ExportError, match="another export is writing it"):
        _claim(path, "ns/x-v0")  # this process is alive: its claim holds (the race of two exports)
    assert not _stale_claim(path)
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    (path / CLAIM).write_text(dead.stdout.strip())  # an exporter that was killed
    assert _stale_claim(path)
    _claim(path, "ns/x-v0")
    assert (path / CLAIM).read_text() == str(os.getpid())
    (path / "data").mkdir()  # a dataset's content: never a stale claim, whoever claimed it
    (path / CLAIM).write_text(dead.stdout.strip())
    assert not _stale_claim(path)


def test_the_importer_on_a_full_disk_says_so_in_one_line_and_ends(full_disk):
    importer = Path(sys.executable).with_name("rerun-importer-ink")
    with open(full_disk / "imp.rrd", "wb") as out:
        res = subprocess.run([str(importer), str(GOLDEN / "grid-dstar.mcap")], stdout=out, stderr=subprocess.PIPE,
                             text=True, timeout=120)  # before: rerun's stdout sink hung here
    assert res.returncode == 1 and "disk full writing the recording to the standard output" in res.stderr, res.stderr
    assert "Traceback" not in res.stderr and len(res.stderr.strip().splitlines()) == 1, res.stderr
