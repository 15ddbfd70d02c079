"""No import runs back up a layer (docs/architecture.md): each module of ink/ imports only from its
own layer or below, and only the command lines import replay or the benchmarks."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: bottom up; "top" is ink/build.py, record.py, versions.py; "cli" is ink/run.py and ink/train.py
ORDER = ["core", "config", "trace", "planners", "envs", "lowlevel", "loop", "top", "bench", "cli"]
ALLOWED: set[tuple[str, str]] = set()  # none: the priors made of mazes live in ink/envs/priors.py


def layer(module: str) -> str | None:
    parts = module.split(".")
    if parts[0] == "replay":
        return "replay"
    if parts[0] != "ink" or len(parts) == 1:
        return None
    head = parts[1]
    if head in ("core", "trace", "planners", "envs", "lowlevel", "loop", "bench", "config"):
        return head
    if head == "plugins":  # which planners exist: the config's question (it loads them through entry points)
        return "config"
    return "cli" if head in ("run", "train") else "top"


def imports(path: Path) -> set[str]:
    """The modules a file imports when it runs (not those under ``if TYPE_CHECKING:``, for types only)."""
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and getattr(node.test, "id", None) == "TYPE_CHECKING":
            node.body = []
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return out


def test_no_import_runs_back_up_a_layer():
    wrong = []
    for path in sorted((ROOT / "ink").rglob("*.py")):
        module = ".".join(path.relative_to(ROOT).with_suffix("").parts)
        mine = layer(module)
        if mine == "cli":
            continue
        for target in imports(path):
            theirs = layer(target)
            if theirs is None or (module, target) in ALLOWED:
                continue
            if theirs == "replay" or ORDER.index(theirs) > ORDER.index(mine):
                wrong.append(f"{module} ({mine}) imports {target} ({theirs})")
    assert not wrong, "imports up a layer:\n" + "\n".join(wrong)


def test_the_check_sees_an_upward_import(tmp_path):
    # the check itself: a planner importing the loop is caught
    probe = tmp_path / "probe.py"
    probe.write_text("from typing import TYPE_CHECKING\nfrom ink.loop.agent import Agent\nimport replay.view\n"
                     "if TYPE_CHECKING:\n    from ink.bench import paired\n")
    found = {layer(t) for t in imports(probe)} - {None}  # the TYPE_CHECKING import is not one
    assert found == {"loop", "replay"} and ORDER.index("loop") > ORDER.index("planners")
