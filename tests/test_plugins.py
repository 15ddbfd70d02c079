"""Planners from outside InK (issue #32): registered through entry points as the built-ins are, run,
compared, reproduced and swept like them; their traces say which distribution made them.

Two outside planners: ``ghost``, a distribution made here on PYTHONPATH (a ``.dist-info`` with its
entry point, so the mechanism is tested without pip), and the repository's example package
``examples/lrta_planner`` (installed by the README's test command), with an oracle of its own."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = ROOT / "tests" / "data" / "golden"

GHOST = '''
from dataclasses import dataclass
from ink.config import ConfigError
from ink.core.grid import WALL, tie_order
from ink.core.search import astar
from ink.planners.base import Decision, NoPathError
from ink.plugins import PlannerPlugin

@dataclass
class GhostConf:
    name: str = "ghost"
    tie: str = "LDRU"
    subgoals: str = "${oc.select:env.subgoals,cell}"  # InK's subgoal rules, the env's default (docs/extending.md)
    clearance: float = 0.1
    def __post_init__(self):
        if sorted(self.tie) != sorted("URDL"):
            raise ConfigError(f"planner.tie: {self.tie!r} is not an order of U, R, D, L")

class Ghost:
    name = "ghost"
    def __init__(self, conf, task):
        self.order = tie_order(conf.tie)
    def reset(self, knowledge, start, goal):
        self.goal = goal
    def decide(self, knowledge, cell):
        r = astar(knowledge.cells != WALL, cell, self.goal, self.order)
        if not r.path:
            raise NoPathError("cut off")
        return Decision(r.path[1], expected_cost=float(r.cost), path=list(r.path))

PLUGIN = PlannerPlugin("ghost", GhostConf, Ghost, "A* with another tie order")
'''

BROKEN = '''
import time
from dataclasses import dataclass
from ink.planners.base import Decision

class Jump:
    """Two cells at once."""
    name = "broken:Jump"
    @dataclass
    class Schema:
        name: str = "broken:Jump"
    def __init__(self, conf, task): pass
    def reset(self, knowledge, start, goal): pass
    def decide(self, knowledge, cell):
        return Decision((cell[0] + 2, cell[1]))

class Wall(Jump):
    """Walks right, then up, until it knows a wall beside it: then proposes that wall."""
    def decide(self, knowledge, cell):
        near = [(cell[0] + dx, cell[1] + dy) for dx, dy in ((1, 0), (0, 1), (-1, 0), (0, -1))]
        near = [n for n in near if knowledge.in_bounds(n)]
        walls = [n for n in near if knowledge[n] == WALL]
        return Decision(walls[0] if walls else next(n for n in near if knowledge.passable(n)))

class Raises(Jump):
    def decide(self, knowledge, cell):
        raise KeyError("the plug-in's own bug")

class Hangs(Jump):
    def decide(self, knowledge, cell):
        time.sleep(60)

from ink.core.grid import WALL
'''


def distribution(d: Path, name: str, version: str, module: str, source: str, group: str, entry: str) -> Path:
    """``d`` made a directory that, on PYTHONPATH, installs the distribution ``name`` ``version``:
    the module ``module`` (its ``source``) and its entry point ``entry = module:PLUGIN`` in ``group``."""
    d.mkdir(parents=True, exist_ok=True)
    (d / f"{module}.py").write_text(source)
    info = d / f"{name.replace('-', '_')}-{version}.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n")
    (info / "entry_points.txt").write_text(f"[{group}]\n{entry} = {module}:PLUGIN\n")
    return d


@pytest.fixture(scope="module")
def ghost(tmp_path_factory) -> Path:
    """A directory that, on PYTHONPATH, installs the distribution ink-ghost 0.3 with its entry point."""
    return distribution(tmp_path_factory.mktemp("ghost"), "ink-ghost", "0.3", "ghost_planner", GHOST, "ink.planners", "ghost")


def cli(*args: str, pythonpath: Path | None = None, cwd: Path = ROOT, timeout: int = 300) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    if pythonpath is not None:
        env["PYTHONPATH"] = str(pythonpath)
    return subprocess.run([sys.executable, "-m", *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


def one_line(res: subprocess.CompletedProcess, code: int, text: str) -> None:
    assert res.returncode == code and text in res.stderr and "Traceback" not in res.stderr, res.stderr
    assert len([ln for ln in res.stderr.splitlines() if ln.startswith("error:")]) == 1, res.stderr


def test_the_built_ins_register_through_the_same_entry_points_as_plug_ins():
    from ink.plugins import registered

    eps = {ep.name: ep for ep in metadata.entry_points(group="ink.planners")}
    builtins = {"astar", "dstar", "bwts", "exact", "bamcp", "fullgraph", "sorb"}
    assert builtins <= set(eps) and {eps[n].dist.name for n in builtins} == {"ink"}
    found = registered()
    assert all(found[n].distribution == "ink" and found[n].plugin.name == n for n in builtins)
    assert {p.stem for p in (ROOT / "conf" / "planner").glob("*.yaml")} <= builtins  # no YAML without its plug-in
    from ink.plugins import registered_lowlevels

    lows = {ep.name: ep for ep in metadata.entry_points(group="ink.lowlevels")}
    assert {p.stem for p in (ROOT / "conf" / "lowlevel").glob("*.yaml")} <= set(lows)
    assert all(registered_lowlevels()[n].distribution == "ink" for n in ("policy", "ant", "ant_steady", "scripted", "sb3"))


def test_a_plug_in_planner_runs_validates_shows_in_help_and_its_trace_names_its_distribution(ghost, tmp_path):
    res = cli("ink.run", "planner=ghost", "env=pointenv", "lowlevel=scripted", "goals=2", f"logs_dir={tmp_path}",
              pythonpath=ghost)
    assert res.returncode == 0 and "ghost on pointenv" in res.stdout, res.stderr
    from ink.trace import read_trace

    meta = read_trace(tmp_path / "run.mcap").metadata
    assert len(meta["plugin"].pop("sha256")) == 64  # its code's hash (test_security checks what replay does with it)
    assert meta["plugin"] == {"planner": "ghost", "distribution": "ink-ghost", "version": "0.3",
                              "source": "ghost_planner:PLUGIN"}
    assert meta["versions"]["ink-ghost"] == "0.3"
    one_line(cli("ink.run", "planner=ghost", "planner.tie=UUDL", f"logs_dir={tmp_path}", pythonpath=ghost), 2,
             "planner.tie: 'UUDL' is not an order")
    one_line(cli("ink.run", "planner=ghost", "planner.depth=3", f"logs_dir={tmp_path}", pythonpath=ghost), 2,
             "planner.depth: not an option of GhostConf (its options: name, tie, subgoals, clearance)")
    helped = cli("ink.run", "planner=ghost", "--help", pythonpath=ghost).stdout
    assert "ghost" in next(ln for ln in helped.splitlines() if ln.startswith("planner:")) and "tie: LDRU" in helped


def test_replay_of_a_plug_in_trace_reproduces_and_without_the_plug_in_names_what_to_install(ghost, tmp_path):
    assert cli("ink.run", "planner=ghost", "goals=3", f"logs_dir={tmp_path}", pythonpath=ghost).returncode == 0
    trace = tmp_path / "run.mcap"
    res = cli("replay", "reproduce", str(trace), pythonpath=ghost)
    assert res.returncode == 0 and "identical" in res.stdout, res.stdout + res.stderr
    one_line(cli("replay", "reproduce", str(trace)), 2,
             "planner=ghost comes from the distribution ink-ghost 0.3, which is not installed: pip install ink-ghost")
    # compare needs the recorded planner only for its baseline: the candidates' rows stand
    res = cli("replay", "compare", str(trace), "--planners", "dstar")
    assert res.returncode == 1 and "pip install ink-ghost" in res.stdout, res.stdout
    assert sum("dstar     closed_loop" in ln and "FAILED" not in ln for ln in res.stdout.splitlines()) == 1, res.stdout


def test_a_plug_in_is_compared_on_traces_other_planners_recorded_with_its_settings_and_paired(ghost, tmp_path):
    out = tmp_path / "rows.json"
    res = cli("replay", "compare", str(GOLDEN / "grid-dstar.mcap"), str(GOLDEN / "pointenv-dstar.mcap"),
              "--planners", "ghost", "dstar", "--set", "ghost.tie=URDL", "--out", str(out), pythonpath=ghost)
    assert res.returncode == 0, res.stdout + res.stderr
    rows = [r for r in json.loads(out.read_text()) if r["planner"] == "ghost"]
    assert {r["mode"] for r in rows} == {"open_loop", "closed_loop"} and all(r["error"] is None for r in rows)
    assert all(r["candidate_options"] == ["planner.tie=URDL"] for r in rows)
    # with D* Lite's own tie order, A* on the same map agrees with every recorded D* decision; on
    # the point env those are polyline subgoals, which the plug-in makes too: its schema declares
    # subgoals and clearance, so it takes the recording's
    assert all(r["agreement"] == 1.0 for r in rows if r["mode"] == "open_loop")
    assert "ghost[tie=URDL] vs dstar re-run (closed loop in the grid world" in res.stdout
    assert "ghost[tie=URDL] vs dstar re-run (closed loop in the maze's symbolic abstraction" in res.stdout


@pytest.fixture(scope="module")
def lrta_installed() -> None:
    try:
        metadata.version("ink-lrta")
    except metadata.PackageNotFoundError:
        pytest.fail("the example plug-in is not installed: pip install -e examples/lrta_planner (the README's test "
                    "command does)")


def test_lrta_reaches_every_reachable_goal_and_never_beats_the_shortest_path(lrta_installed):
    """LRTA*'s known guarantee (Korf 1990) on random maps, against BFS on the true map."""
    from ink.core.belief import BeliefSet
    from ink.core.search import UNREACHABLE, distance_field
    from ink.loop.evaluate import evaluate
    from ink.planners import make_planner

    rng = np.random.default_rng(3)
    worlds = []
    while len(worlds) < 40:
        w = rng.random((8, 8)) < 0.3
        w[0, 0] = w[7, 7] = False
        if distance_field(w, (7, 7))[0, 0] < UNREACHABLE:
            worlds.append(w)
    belief = BeliefSet(np.stack(worlds), tuple(str(i) for i in range(len(worlds))))
    ev = evaluate(make_planner("lrta", shape=(8, 8), goal=(7, 7)), belief, (0, 0), (7, 7))
    shortest = np.array([distance_field(w, (7, 7))[0, 0] for w in worlds])
    assert ev.all_reached
    assert (ev.steps >= shortest).all() and (ev.steps > shortest).any()


def test_the_example_plug_in_runs_compares_reproduces_and_sweeps(lrta_installed, tmp_path):
    assert cli("ink.run", "planner=lrta", "env=pointenv", "lowlevel=scripted", f"logs_dir={tmp_path}").returncode == 0
    res = cli("replay", "reproduce", str(tmp_path / "run.mcap"))
    assert res.returncode == 0 and "identical" in res.stdout, res.stdout + res.stderr
    out = tmp_path / "rows.json"
    res = cli("replay", "compare", str(GOLDEN / "grid-dstar.mcap"), str(GOLDEN / "grid-bwts-hv.mcap"),
              "--planners", "lrta", "dstar", "bwts", "--out", str(out))
    assert res.returncode == 0 and "lrta vs dstar re-run" in res.stdout and "bwts vs dstar re-run" in res.stdout, res.stdout
    lrta = [(r["recorded_planner"], r["mode"]) for r in json.loads(out.read_text()) if r["planner"] == "lrta"]
    assert sorted(set(lrta)) == [("bwts", "closed_loop"), ("bwts", "open_loop"), ("dstar", "closed_loop"),
                                 ("dstar", "open_loop")]
    res = cli("ink.run", "-m", "planner=lrta,dstar", f"logs_dir={tmp_path / 'sweep'}")
    assert res.returncode == 0, res.stderr
    assert len(list((tmp_path / "sweep" / "multirun").rglob("trace.mcap"))) == 2


def test_a_broken_plug_in_is_named_and_fails_only_its_own_rows(tmp_path):
    (tmp_path / "broken.py").write_text(BROKEN)
    res = cli("ink.run", "planner=broken:Jump", f"logs_dir={tmp_path}", cwd=tmp_path)
    one_line(res, 1, "planner broken:Jump proposed the subgoal (2, 0) from (0, 0): not a 4-neighbour")
    from ink.trace import EpisodeMsg, read_trace

    ends = [r.message for r in read_trace(tmp_path / "run.mcap").records if isinstance(r.message, EpisodeMsg)]
    assert ends[-1].outcome == "error" and "not a 4-neighbour" in ends[-1].message
    out = tmp_path / "rows.json"
    res = cli("replay", "compare", str(GOLDEN / "grid-dstar.mcap"), "--planners", "broken:Jump", "broken:Wall",
              "broken:Raises", "broken:Hangs", "astar", "--time-limit", "2", "--out", str(out), cwd=tmp_path)
    rows = json.loads(out.read_text())
    errors = {(r["planner"], r["mode"]): r["error"] for r in rows if r["error"]}
    assert res.returncode == 1 and len(errors) == 8, errors
    assert all("not a 4-neighbour" in e for (p, _), e in errors.items() if p == "broken:Jump")
    assert all("a known wall" in e for (p, _), e in errors.items() if p == "broken:Wall")
    assert all("the plug-in's own bug" in e for (p, _), e in errors.items() if p == "broken:Raises")
    assert all("took longer than --time-limit 2 s" in e for (p, _), e in errors.items() if p == "broken:Hangs")
    astar = [r for r in rows if r["planner"] == "astar"]
    assert len(astar) == 6 and all(r["error"] is None for r in astar)  # 3 goals, both modes: they stand


def test_a_module_path_planner_and_a_users_config_dir(tmp_path):
    (tmp_path / "mine.py").write_text(GHOST.replace('"ghost"', '"mine:PLUGIN"'))
    res = cli("ink.run", "planner=mine:PLUGIN", "planner.tie=URDL", f"logs_dir={tmp_path}", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    res = cli("replay", "compare", str(GOLDEN / "grid-dstar.mcap"), "--planners", "mine:PLUGIN", cwd=tmp_path)
    assert res.returncode == 0 and "mine:PLUGIN vs dstar re-run" in res.stdout, res.stdout + res.stderr
    one_line(cli("ink.run", "planner=nowhere:Planner", f"logs_dir={tmp_path}", cwd=tmp_path), 2,
             "cannot import Planner from nowhere")
    conf = tmp_path / "conf" / "planner"
    conf.mkdir(parents=True)
    (conf / "dstar_ldru.yaml").write_text("defaults:\n  - dstar\n  - _self_\n"
                                          "tie: LDRU\n")
    for flags in (["--config-dir", str(tmp_path / "conf")], [f"hydra.searchpath=[file://{tmp_path / 'conf'}]"]):
        res = cli("ink.run", "planner=dstar_ldru", *flags, f"logs_dir={tmp_path}", cwd=tmp_path)
        assert res.returncode == 0 and "dstar on grid" in res.stdout, res.stderr
        one_line(cli("ink.run", "planner=dstar_ldru", "planner.tie=ABCD", *flags, f"logs_dir={tmp_path}"), 2,
                 "planner.tie: 'ABCD' is not a tie order")


def docs_block(marker: str, lang: str = "python") -> str:
    """The first ```lang block after ``<!-- tested: MARKER`` in docs/extending.md: the docs' own text."""
    text = (ROOT / "docs" / "extending.md").read_text()
    after = text[text.index(f"<!-- tested: {marker}"):]
    start = after.index(f"```{lang}\n") + len(lang) + 4
    return after[start:after.index("```", start)]


GHOST_LOWLEVEL = docs_block("push_lowlevel.py")


def test_a_plug_in_low_level_drives_a_run_and_its_trace_names_its_distribution(tmp_path):
    d = distribution(tmp_path / "site", "ink-push", "1.2", "push_lowlevel", GHOST_LOWLEVEL, "ink.lowlevels", "push")
    logs = tmp_path / "logs"
    res = cli("ink.run", "env=pointenv", "lowlevel=push", "lowlevel.gain=1.5", f"logs_dir={logs}", pythonpath=d)
    assert res.returncode == 0 and "dstar on pointenv" in res.stdout, res.stderr
    from ink.trace import read_trace

    meta = read_trace(logs / "run.mcap").metadata
    assert len(meta["lowlevel_plugin"].pop("sha256")) == 64
    assert meta["lowlevel_plugin"] == {"lowlevel": "push", "distribution": "ink-push", "version": "1.2",
                                       "source": "push_lowlevel:PLUGIN"}
    one_line(cli("ink.run", "env=pointenv", "lowlevel=push", "lowlevel.gain=0", f"logs_dir={logs}", pythonpath=d), 2,
             "lowlevel.gain: must be > 0")
    assert "push" in next(ln for ln in cli("ink.run", "--help", pythonpath=d).stdout.splitlines() if ln.startswith("lowlevel:"))
    res = cli("replay", "reproduce", str(logs / "run.mcap"), pythonpath=d)
    assert res.returncode == 0 and "identical" in res.stdout, res.stdout + res.stderr
    one_line(cli("replay", "reproduce", str(logs / "run.mcap")), 2,
             "lowlevel=push comes from the distribution ink-push 1.2, which is not installed: pip install ink-push")
    # uninstalled, its run still re-plans on the map (neither mode needs the low level) ...
    res = cli("replay", "compare", str(logs / "run.mcap"), "--planners", "dstar", "astar")
    assert res.returncode == 0 and "FAILED" not in res.stdout, res.stdout + res.stderr
    assert len([ln for ln in res.stdout.splitlines() if "_loop " in ln]) == 4
    # ... and only the re-run with the real low level asks for it
    res = cli("replay", "compare", str(logs / "run.mcap"), "--planners", "dstar", "--lowlevel")
    assert "closed_loop FAILED" in res.stdout and "pip install ink-push" in res.stdout, res.stdout


GHOST_ENV = docs_block("calm_env.py")


def test_a_plug_in_env_runs_reproduces_and_its_trace_names_its_distribution(tmp_path):
    toml = docs_block("calm_env.py", "toml")
    assert 'calm = "calm_env:PLUGIN"' in toml  # the entry point distribution() writes
    d = distribution(tmp_path / "site", "ink-calm", "0.1", "calm_env", GHOST_ENV, "ink.envs", "calm")
    logs = tmp_path / "logs"
    after = (ROOT / "docs" / "extending.md").read_text().split("<!-- tested: calm_env.py", 1)[1]
    command = next(ln for ln in after.splitlines() if ln.startswith("python -m ink.run "))[len("python -m "):].split()
    res = cli(*command, f"logs_dir={logs}", pythonpath=d)
    assert res.returncode == 0 and "dstar on calm" in res.stdout, res.stderr
    from ink.trace import read_trace

    trace = read_trace(logs / "run.mcap")
    assert trace.metadata["env_plugin"]["distribution"] == "ink-calm" and trace.on("/world")[0].layout_name == "medium"
    res = cli("replay", "reproduce", str(logs / "run.mcap"), pythonpath=d)
    assert res.returncode == 0 and "identical" in res.stdout, res.stdout + res.stderr
    one_line(cli("replay", "reproduce", str(logs / "run.mcap")), 2,
             "env=calm comes from the distribution ink-calm 0.1, which is not installed: pip install ink-calm")


def test_the_env_schemas_defaults_are_the_point_envs_own_values():
    """An env plug-in inherits a working env from PointEnvConf's defaults (docs/extending.md): they
    are the values of conf/env/pointenv.yaml, which the built-in point env runs with."""
    from dataclasses import asdict

    import yaml

    from ink.config import PointEnvConf

    values = yaml.safe_load((ROOT / "conf" / "env" / "pointenv.yaml").read_text())
    values.pop("defaults")
    assert asdict(PointEnvConf(name="pointenv")) == values
