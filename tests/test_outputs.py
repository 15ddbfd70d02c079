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


def _tmpfs(path: Path, size: str) -> bool:
    path.mkdir()
    return subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)],
                          capture_output=True).returncode == 0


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
