"""Every distribution that ink/ and replay/ import is declared in pyproject.toml's [project]
dependencies (deptry, configured under [tool.deptry]); a fresh install gets what the code imports."""

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def deptry(*args: str) -> subprocess.CompletedProcess:
    """deptry's exit status and its report (it writes to stderr)."""
    return subprocess.run([sys.executable, "-m", "deptry", "ink", "replay", "--no-ansi", *args], cwd=ROOT,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)


def test_the_library_imports_only_declared_distributions():
    r = deptry()
    assert r.returncode == 0, f"deptry found undeclared or unused dependencies:\n{r.stdout}"


def test_an_undeclared_import_fails_the_check(tmp_path):
    # the same configuration without scipy (ink/loop/sorb.py imports it): the check must name it
    text = (ROOT / "pyproject.toml").read_text()
    without = re.sub(r'^\s*"scipy[^\n]*\n', "", text, flags=re.M)
    assert without != text
    (tmp_path / "pyproject.toml").write_text(without)
    r = deptry("--config", str(tmp_path / "pyproject.toml"))
    assert r.returncode != 0 and "ink/loop/sorb.py" in r.stdout and "'scipy'" in r.stdout, r.stdout
