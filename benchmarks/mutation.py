"""Mutation testing of the modules whose bugs would falsify results (cosmic-ray; issue #31).

    pip install -c requirements.lock -e ".[test,mutation]"
    python benchmarks/mutation.py                       every group below (hours on 2 cores; resumable)
    python benchmarks/mutation.py paired sight          some groups
    python benchmarks/mutation.py --sample 40 core      a seeded random sample of 40 mutants per module
    python benchmarks/mutation.py --retest sight        re-run only the survivors (after writing tests)
    python benchmarks/mutation.py --report              the scores so far, and every survivor's diff
    python benchmarks/mutation.py planners --split ../mut2/logs/mutation/planners.sqlite
                                                        half the pending mutants to a second clone (at the
                                                        same commit; there: cosmic-ray exec on its own config)
    python benchmarks/mutation.py planners --merge ../mut2/logs/mutation/planners.sqlite
                                                        its results brought back (both sessions stopped)

Each group mutates its modules one mutant at a time **in place** (cosmic-ray's way: the editable
install, the compiled extensions and the tests' ``python -m ink.run`` children all run the mutant;
a copy elsewhere, mutmut's way, would not be imported by them) and runs the tests that exercise
them; a mutant is killed when they fail. Sessions live in ``logs/mutation/GROUP.sqlite``: a
re-run goes on where the last stopped. A run killed mid-mutant leaves that mutant in the file: the
script refuses to start while a module it mutates has uncommitted changes (``git checkout`` it).
Mutating in place also means nothing else may run on the working tree meanwhile (use a clone).
``--sample N`` (fixed when a session starts) keeps a seeded random sample of N mutants per module
and marks the rest skipped, through cosmic-ray's own session API: the score is then an estimate,
reported with its 95% Wilson interval (the big modules have 300-1000 mutants at 10-90 s each).
Results: ``benchmarks/results/mutation.json`` and the
table in docs/architecture.md ("Testing").

Each mutant first runs only the tests that executed its statement (coverage.py's per-test
contexts, recorded by the group's baseline run into ``logs/mutation/GROUP.lines.json``, quickest
first). The baseline also measures every Python child the tests start (coverage's ``patch =
subprocess``: ``python -m ink.run``, ``python -m replay``, launcher workers), whose lines carry no
test's name. So a statement falls in one of three cases:

- run in-process by some tests, inside a function, in their call phase and never in a child: those tests decide; a
  test that never reached the statement runs as it did unmutated (unless it reads what another
  test computed with the mutant and kept, a cache: each survivor is reviewed by hand, and a
  review's new test kills it on ``--retest``);
- run at import (a module or class body, a ``def`` line's defaults and decorators, where the
  contexts name only the test that first imported it), in a fixture's setup or teardown (a
  module-scoped fixture's work is labelled with its first test alone) or in a child: its in-process tests first,
  then, when they pass, the group's whole command (the module's own test file first where nothing
  ran it in-process);
- run nowhere by the group's tests, in any process: the mutant survives untested, since no test
  executes what it changed (a lines file that is missing or older than ``patch = subprocess``: the
  whole command, as before).

A mutant that changes only annotations Python never evaluates (a function's signature or its
locals', under ``from __future__ import annotations``: nothing here reads them at run time, no
``get_type_hints``, ``singledispatch`` or signature inspection) survives without running tests:
it is equivalent by construction. A kill is therefore a kill under the whole command, a survivor
survived every test that reached what it changed, and a mutant costs its covering tests instead
of the group's whole command.
"""

from __future__ import annotations

import argparse
import ast
import json
import math
import os
import random
import re
import shlex
import subprocess
import sys
import time
from pathlib import Path


ROOT = Path(__file__).resolve().parent.parent
SESSIONS = ROOT / "logs" / "mutation"
RESULTS = ROOT / "benchmarks" / "results" / "mutation.json"
#: one core: -n 0 --dist no override the suite's -n auto --dist worksteal (under a --dist, pytest-cov records
#: no per-test contexts)
PYTEST = f"{sys.executable} -m pytest -x -q -n 0 --dist no -p no:cacheprovider"
COSMIC_RAY = str(Path(sys.executable).with_name("cosmic-ray"))  # the venv's, also when the venv is not activated

#: group -> (modules, the tests that exercise them, seconds a mutant may take)
GROUPS: dict[str, tuple[list[str], str, float]] = {
    "paired": (["ink/bench/paired.py"], "tests/test_paired.py tests/test_survivors.py -k 'bootstrap or relative or paired'", 120),
    "sight": (["ink/core/sight.py"], "tests/test_sight.py tests/test_properties.py tests/test_survivors.py "
              "-k '(sight or straight or farthest or swept) and not factory'", 180),
    "core": (["ink/core/grid.py", "ink/core/belief.py", "ink/core/search.py"],
             "tests/test_core_oracles.py tests/test_belief.py tests/test_dstar.py tests/test_properties.py tests/test_evaluate.py", 300),
    "trace": (["ink/trace/messages.py", "ink/trace/mcap_io.py"],
              "tests/test_trace.py tests/test_properties.py tests/test_trust.py tests/test_core_oracles.py tests/test_golden.py "
              "-k 'test_trace or trip or flip or chunk or crc or write or cut or corrupt or subgoal or golden'", 300),
    "planners": (["ink/planners/astar.py", "ink/planners/dstar.py", "ink/planners/bwts.py", "ink/planners/bwts_planners.py",
                  "ink/planners/bamcp.py", "ink/planners/exact.py", "ink/planners/rollouts.py", "ink/planners/subgoals.py",
                  "ink/planners/fullgraph.py"],
                 "tests/test_dstar.py tests/test_bwts.py tests/test_bamcp.py tests/test_exact.py tests/test_fullgraph.py "
                 "tests/test_compiled.py tests/test_sight.py tests/test_evaluate.py", 600),
    "replay": (["replay/compare.py", "replay/report.py", "replay/reproduce.py"],
               "tests/test_replay.py tests/test_survivors.py tests/test_golden.py tests/test_corpus.py "
               "tests/test_trust.py::test_compare_refuses_candidates_and_options_that_would_not_run_before_any_work "
               "tests/test_trust.py::test_without_the_low_level_candidates_pair_with_the_recorded_planner_re_run_in_the_same_mode "
               "tests/test_trust.py::test_reproduce_of_a_killed_trace_compares_what_it_holds", 600),
    # issue 47: the code added since issue 31
    "weights": (["ink/core/weighting.py", "ink/core/chebyshev.py"],
                "tests/test_weights.py tests/test_floor.py tests/test_near_floor.py", 600),
    "lowlevel": (["ink/lowlevel/continuous.py", "ink/lowlevel/righting.py"],
                 "tests/test_continuous_loop.py tests/test_righting.py tests/test_golden.py", 600),
    "replay_io": (["replay/export.py", "replay/repair.py", "replay/summary.py", "replay/shards.py"],
                  "tests/test_export.py tests/test_repair.py tests/test_corpus.py tests/test_outputs.py tests/test_summary.py", 900),
}


#: the baseline's pytest plugin and its children's ``sitecustomize``: a child started by a test's
#: call (not its fixtures') records its lines under that test's id, ``ID|child``; a child started
#: elsewhere records them under no test ("": the whole command decides such a line's mutants)
CONTEXT_PLUGIN = "ink_mutation_context"
TEST_ENV = "INK_MUTATION_TEST"
CONTEXT_PLUGIN_SOURCE = f'''import os

import pytest


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_call(item):
    os.environ["{TEST_ENV}"] = item.nodeid
    try:
        yield
    finally:
        os.environ.pop("{TEST_ENV}", None)
'''
CHILD_CONTEXT_SOURCE = f'''import os

if os.environ.get("{TEST_ENV}"):
    try:
        import coverage

        cov = coverage.Coverage.current()  # started by coverage's .pth (patch = subprocess) before this runs
        if cov is not None:
            cov.switch_context(os.environ["{TEST_ENV}"] + "|child")
    except Exception:  # noqa: BLE001 - a measurement aid: never the child's failure
        pass
'''


def lines_file(group: str) -> Path:
    return SESSIONS / f"{group}.lines.json"


def baseline_with_coverage(group: str) -> subprocess.CompletedProcess:
    """Run the group's tests unmutated, recording which tests execute each line of its modules."""
    modules, tests, _ = GROUPS[group]
    data, rc, hooks = SESSIONS / f"{group}.coverage", SESSIONS / f"{group}.coveragerc", SESSIONS / "child-contexts"
    data.unlink(missing_ok=True)
    rc.write_text("[run]\npatch = subprocess\n")  # children measured too
    hooks.mkdir(parents=True, exist_ok=True)  # ... and named for the test whose call started them
    (hooks / f"{CONTEXT_PLUGIN}.py").write_text(CONTEXT_PLUGIN_SOURCE)
    (hooks / "sitecustomize.py").write_text(CHILD_CONTEXT_SOURCE)
    path = os.pathsep.join(p for p in (str(hooks), os.environ.get("PYTHONPATH", "")) if p)
    env = {**os.environ, "COVERAGE_FILE": str(data), "PYTHONPATH": path}
    cov = " ".join(f"--cov={pkg}" for pkg in sorted({Path(m).parent.as_posix().replace('/', '.') for m in modules}))
    done = subprocess.run(f"{PYTEST} -p {CONTEXT_PLUGIN} --cov-config={rc} --cov-context=test --cov-report= --durations=0 "
                          f"--durations-min=0 {cov} {tests}", shell=True, cwd=ROOT, capture_output=True, text=True, env=env)
    if done.returncode == 0:
        lines_file(group).write_text(json.dumps({"lines": covering_tests(data, modules), "seconds": durations(done.stdout),
                                                 "children": True}))
    return done


def durations(pytest_output: str) -> dict[str, float]:
    """Seconds per test (setup, call and teardown) from pytest's ``--durations=0`` report."""
    out: dict[str, float] = {}
    for m in re.finditer(r"^([0-9.]+)s (?:setup|call|teardown) +(\S.*?)\s*$", pytest_output, re.M):
        out[m.group(2)] = out.get(m.group(2), 0.0) + float(m.group(1))
    return out


def covering_tests(data_file: Path, modules: list[str]) -> dict[str, dict[str, list[str]]]:
    """module -> line -> the pytest node ids that executed it, and "" where a context cannot say
    which tests depend on it: import or collection time, a child process, or a fixture's setup or
    teardown (a module-scoped fixture's work is labelled with the first test that asked for it)."""
    from coverage import CoverageData

    def ids(contexts: set[str]) -> list[str]:
        out = {c.rsplit("|", 1)[0] for c in contexts}
        if any(c == "" or c.endswith(("|setup", "|teardown")) for c in contexts):
            out.add("")
        return sorted(out)

    data = CoverageData(basename=str(data_file))
    data.read()
    out: dict[str, dict[str, list[str]]] = {}
    for mod in modules:
        path = str((ROOT / mod).resolve())
        by_line = data.contexts_by_lineno(path) if path in data.measured_files() else {}
        out[mod] = {str(line): ids(set(ctx)) for line, ctx in by_line.items()}
    return out


def committed(module: str) -> str:
    return subprocess.run(["git", "show", f"HEAD:{module}"], cwd=ROOT, capture_output=True, text=True, check=True).stdout


def mutated_lines(modules: list[str]) -> dict[str, list[int]]:
    """The lines of the committed modules that the mutant in the working tree changed (git diff -U0)."""
    diff = subprocess.run(["git", "diff", "-U0", "--", *modules], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    out: dict[str, list[int]] = {}
    mod = None
    for line in diff.splitlines():
        if line.startswith("--- a/"):
            mod = line[len("--- a/"):]
        elif line.startswith("@@") and mod is not None:
            start, _, count = re.match(r"@@ -(\d+)(,(\d+))?", line).groups()
            n = 1 if count is None else max(int(count), 1)
            out.setdefault(mod, []).extend(range(int(start), int(start) + n))
    return out


def statements(source: str, lines: list[int]) -> list[tuple[list[int], bool]]:
    """For each changed line: the lines coverage.py may have recorded it under (itself, then the
    first line of the innermost statement holding it, decorators included), and whether that
    statement runs at import (outside every function: a module or class body, a ``def`` line's
    defaults and decorators), where per-test contexts name only the test that first imported it."""
    tree = ast.parse(source)
    inside: dict[ast.AST, bool] = {}  # statement -> within a function's body

    def walk(node: ast.AST, in_function: bool) -> None:
        in_function = in_function or isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.stmt):
                inside[child] = in_function
            walk(child, in_function)

    walk(tree, False)

    def start(n: ast.stmt) -> int:
        return min([n.lineno, *(d.lineno for d in getattr(n, "decorator_list", []))])

    out = []
    for line in lines:
        holding = [n for n in inside if start(n) <= line <= (n.end_lineno or n.lineno)]
        if not holding:
            out.append(([line], True))
            continue
        inner = max(holding, key=start)
        out.append(([line, inner.lineno, start(inner)], not inside[inner]))
    return out


def annotation_only(original: str, mutated: str) -> bool:
    """Whether two versions of a module differ only in annotations Python never evaluates: a
    function's parameters and return, and local variables, in a module with ``from __future__ import
    annotations`` (class-level annotations are left in: dataclasses, msgspec and OmegaConf read them)."""
    def erased(source: str) -> str | None:
        tree = ast.parse(source)
        if not any(isinstance(n, ast.ImportFrom) and n.module == "__future__" and any(a.name == "annotations" for a in n.names)
                   for n in tree.body):
            return None
        for fn in ast.walk(tree):
            if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                fn.returns = None
                a = fn.args
                for arg in [*a.posonlyargs, *a.args, *a.kwonlyargs, a.vararg, a.kwarg]:
                    if arg is not None:
                        arg.annotation = None
                for node in ast.walk(fn):
                    if isinstance(node, ast.AnnAssign):
                        node.annotation = ast.Constant(None)
        return ast.dump(tree)

    before = erased(original)
    return before is not None and before == erased(mutated)


#: the covering tests' limit: this many seconds plus this many times their baseline's (a mutant that
#: makes a loop endless is a kill; cosmic-ray's own timeout, minutes, would wait it out)
HANG_SECONDS, HANG_FACTOR = 60.0, 3.0


def _die_with_parent() -> None:
    """In the tests' process (Linux): SIGKILL when this script dies, as cosmic-ray's own timeout
    kills it (the tests run in a session of their own, which that kill would not reach)."""
    import ctypes
    import signal

    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except OSError:
        pass


def covering_run(tests: list[str], limit: float) -> int:
    """pytest on ``tests``: its exit status, 1 when it runs past ``limit`` seconds (its process group
    ended: the tests' children too)."""
    import signal

    proc = subprocess.Popen(shlex.split(PYTEST) + tests, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True, preexec_fn=_die_with_parent)
    try:
        return proc.wait(timeout=limit)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        print(f"the covering tests ran past {limit:.0f} s: a hang, killed")
        return 1


def run_tests(group: str) -> int:
    """cosmic-ray's test command: the mutant's covering tests first, then, where an import or a child
    process also ran its statement, the whole command; a mutant of annotations alone
    (:func:`annotation_only`) or of statements no test ran (:func:`statements`) survives untested."""
    modules, tests, _ = GROUPS[group]
    recorded = json.loads(lines_file(group).read_text()) if lines_file(group).exists() else {}
    covered, seconds = recorded.get("lines", {}), recorded.get("seconds", {})
    children = bool(recorded.get("children"))  # else a child's lines are absent, not empty-context
    selected: set[str] = set()
    whole = not covered
    changed = mutated_lines(modules)
    original = {mod: committed(mod) for mod in changed}  # git show: once a module
    if changed and all(annotation_only(original[mod], (ROOT / mod).read_text()) for mod in changed):
        print("annotations only: never evaluated, an equivalent mutant")
        return 0
    ran_anywhere = False
    for mod, lines in changed.items():
        for candidates, at_import in statements(original[mod], lines):
            found = [covered.get(mod, {}).get(str(line)) for line in candidates]
            ids = next((i for i in found if i is not None), None)
            if ids is None and children and not at_import:
                continue  # no process of the group's tests executed this statement
            ran_anywhere = True
            if at_import or not children or not ids or "" in ids:  # import, a child, or a lines file without children
                whole = True
            selected.update(i for i in ids or [] if i)
    if covered and children and not ran_anywhere:
        print("no test executes the mutated statement, in any process: it survives untested")
        return 0
    if whole and not selected:  # nothing ran it in-process: the module's own test file, where the command names it, first
        words = shlex.split(tests)
        own = {f"tests/test_{Path(mod).stem}.py" for mod in changed}
        selected = set() if "-k" in words else own.intersection(words)
    if selected:
        # quickest first: with -x a kill costs the tests up to the first that fails; the quickest
        # alone first, under its own limit, so that a hang (which every covering test meets) costs
        # a minute, not the sum of the others' limits
        ordered = sorted(selected, key=lambda t: (seconds.get(t, 0.0), t))
        code = covering_run(ordered[:1], HANG_SECONDS + HANG_FACTOR * seconds.get(ordered[0], 0.0))
        if code == 0 and len(ordered) > 1:
            code = covering_run(ordered[1:], HANG_SECONDS + HANG_FACTOR * sum(seconds.get(t, 0.0) for t in ordered[1:]))
        if code == 1:  # a covering test failed, or hung: killed
            return 1
        if code == 0 and not whole:  # only these tests ever reached the mutated statement, and they pass
            return 0
    return subprocess.run(f"{PYTEST} {tests}", shell=True, cwd=ROOT).returncode


def config(group: str) -> Path:
    modules, tests, timeout = GROUPS[group]
    SESSIONS.mkdir(parents=True, exist_ok=True)
    path = SESSIONS / f"{group}.toml"
    mods = ", ".join(json.dumps(m) for m in modules)
    path.write_text(f"""[cosmic-ray]
module-path = [{mods}]
timeout = {timeout}
excluded-modules = []
test-command = {json.dumps(f"{sys.executable} {Path(__file__).resolve()} --run-tests {group}")}

[cosmic-ray.distributor]
name = "local"
""")
    return path


def sample(session: Path, n: int, seed: int = 0) -> None:
    """Keep ``n`` mutants per module, chosen with ``seed``; mark the others skipped (cosmic-ray's outcome)."""
    from cosmic_ray.work_db import use_db
    from cosmic_ray.work_item import WorkerOutcome, WorkResult

    with use_db(str(session)) as db:
        per: dict[str, list[tuple]] = {}
        for item in db.work_items:  # job ids are random: order by what the mutant is, so a sample is reproducible
            m = item.mutations[0]
            per.setdefault(str(m.module_path), []).append((tuple(m.start_pos), m.operator_name, m.occurrence, item.job_id))
        skip = []
        for _mod, jobs in sorted(per.items()):
            jobs.sort()
            keep = set(random.Random(seed).sample(range(len(jobs)), min(n, len(jobs))))
            skip += [job[-1] for i, job in enumerate(jobs) if i not in keep]
        db.set_multiple_results(skip, WorkResult(worker_outcome=WorkerOutcome.SKIPPED, output="not in the sample"))


def forget_survivors(session: Path) -> int:
    """Drop the survivors' results so that the next exec runs them again; return how many."""
    from cosmic_ray.work_db import use_db
    from cosmic_ray.work_db import WorkResultStorage

    with use_db(str(session)) as db, db._session_maker.begin() as s:  # cosmic-ray has no public call for this
        rows = s.query(WorkResultStorage).filter(WorkResultStorage.test_outcome == "survived")
        n = rows.count()
        rows.delete()
    return n


def split(session: Path, other: Path, seed: int = 1) -> int:
    """Copy ``session`` to ``other`` (a second clone's ``logs/mutation/GROUP.sqlite``, the clone at the
    session's commit) and mark half of its pending mutants, a seeded draw, skipped there: that clone
    runs the other half (``cosmic-ray exec`` on its own config), and :func:`merge` brings its results
    back. Returns how many it runs."""
    import shutil

    from cosmic_ray.work_db import use_db
    from cosmic_ray.work_item import WorkerOutcome, WorkResult

    shutil.copyfile(session, other)
    with use_db(str(other)) as db:
        pending = sorted(item.job_id for item in db.pending_work_items)
        keep = set(random.Random(seed).sample(pending, len(pending) - len(pending) // 2))
        db.set_multiple_results(sorted(set(pending) - keep),
                                WorkResult(worker_outcome=WorkerOutcome.SKIPPED, output="the other clone's half"))
    return len(keep)


def merge(session: Path, other: Path) -> int:
    """The results ``other`` (a copy of ``session`` that another clone ran: :func:`split`) holds for
    mutants still pending in ``session``, copied in; returns how many. Stop both sessions first."""
    from cosmic_ray.work_db import use_db

    with use_db(str(other)) as theirs:
        done = {item.job_id: result for item, result in theirs.completed_work_items
                if result.worker_outcome.value != "skipped"}
    with use_db(str(session)) as db:
        ours = {item.job_id for item in db.pending_work_items} & done.keys()
        for job in sorted(ours):
            db.set_result(job, done[job])
    return len(ours)


def run(group: str, n: int | None = None, retest: bool = False) -> None:
    modules = GROUPS[group][0]
    if subprocess.run(["git", "diff", "--quiet", "--", *modules], cwd=ROOT).returncode:
        sys.exit(f"error: {' '.join(modules)} has uncommitted changes (an interrupted run leaves its mutant in the "
                 f"file): commit them, or restore the file with git checkout -- {' '.join(modules)}")
    cfg, session = config(group), SESSIONS / f"{group}.sqlite"
    baseline = baseline_with_coverage(group)
    if baseline.returncode:  # every mutant would count as killed
        tail = "\n".join((baseline.stdout + baseline.stderr).strip().splitlines()[-5:])
        sys.exit(f"error: {group}'s tests fail without any mutant (is the install current? pip install -e "
                 f"\".[test,mutation]\"):\n{tail}")
    if not session.exists():
        subprocess.run([COSMIC_RAY, "init", str(cfg), str(session)], cwd=ROOT, check=True)
        if n is not None:
            sample(session, n)
    elif retest:
        print(f"{group}: re-testing {forget_survivors(session)} survivors", flush=True)
    t0 = time.time()
    subprocess.run([COSMIC_RAY, "exec", str(cfg), str(session)], cwd=ROOT, check=True)
    print(f"{group}: {time.time() - t0:.0f} s this run", flush=True)


def results(group: str) -> dict | None:
    from ink.bench.paired import wilson  # not at the top: --run-tests must not import a module it may be mutating

    session = SESSIONS / f"{group}.sqlite"
    if not session.exists():
        return None
    out = subprocess.run([COSMIC_RAY, "dump", str(session)], cwd=ROOT, capture_output=True, text=True, check=True)
    per: dict[str, dict] = {}
    for line in out.stdout.splitlines():
        item, result = json.loads(line)
        for m in item["mutations"]:
            mod = str(Path(m["module_path"]).relative_to(ROOT)) if Path(m["module_path"]).is_absolute() else m["module_path"]
            d = per.setdefault(mod, {"mutants": 0, "killed": 0, "survived": 0, "incompetent": 0, "pending": 0,
                                     "skipped": 0, "survivors": []})
            d["mutants"] += 1
            if result is None:
                d["pending"] += 1
                continue
            if result.get("worker_outcome") == "skipped":
                d["skipped"] += 1
                continue
            outcome = result.get("test_outcome")
            d[outcome if outcome in ("killed", "survived", "incompetent") else "pending"] += 1
            if outcome == "survived":
                d["survivors"].append({"line": m["start_pos"][0], "operator": m["operator_name"],
                                       "occurrence": m["occurrence"], "diff": result.get("diff", "")})
    for d in per.values():
        done = d["killed"] + d["survived"]
        d["score"] = round(d["killed"] / done, 3) if done else None
        d["interval95"] = [round(x, 3) for x in wilson(d["killed"], done)] if d["skipped"] and done else None
    return per


def report() -> dict:
    out = {g: results(g) for g in GROUPS}
    print(f"{'module':<34} {'mutants':>7} {'skipped':>7} {'killed':>6} {'surv.':>5} {'incomp.':>7} {'pending':>7} {'score':>6}"
          "  (95% interval, sampled modules)")
    for g, per in out.items():
        for mod, d in sorted((per or {}).items()):
            score = "-" if d["score"] is None else f"{d['score']:.3f}"
            ci = f"  [{d['interval95'][0]:.2f}, {d['interval95'][1]:.2f}]" if d.get("interval95") else ""
            print(f"{mod:<34} {d['mutants']:>7} {d.get('skipped', 0):>7} {d['killed']:>6} {d['survived']:>5} "
                  f"{d['incompetent']:>7} {d['pending']:>7} {score:>6}{ci}")
    RESULTS.write_text(json.dumps(out, indent=1))
    print(f"wrote {RESULTS.relative_to(ROOT)}")
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("groups", nargs="*", help=f"default: every group ({', '.join(GROUPS)})")
    ap.add_argument("--report", action="store_true", help="only print the scores so far")
    ap.add_argument("--retest", action="store_true", help="run the survivors of the groups' sessions again")
    ap.add_argument("--run-tests", metavar="GROUP", help=argparse.SUPPRESS)  # the test command cosmic-ray runs
    ap.add_argument("--sample", type=int, metavar="N", help="a new session tests a seeded sample of N mutants per module")
    ap.add_argument("--split", metavar="OTHER", help="GROUP's session copied to OTHER (another clone's logs/mutation/GROUP.sqlite) "
                    "with half its pending mutants left there to run")
    ap.add_argument("--merge", metavar="OTHER", help="the results OTHER holds for GROUP's pending mutants, copied in")
    args = ap.parse_args()
    if args.run_tests:
        return run_tests(args.run_tests)
    if args.split or args.merge:
        if len(args.groups) != 1 or args.groups[0] not in GROUPS:
            ap.error("--split and --merge take one group")
        session = SESSIONS / f"{args.groups[0]}.sqlite"
        if args.split:
            print(f"{args.split}: {split(session, Path(args.split))} pending mutants to run there")
        else:
            print(f"{session}: {merge(session, Path(args.merge))} results merged in")
        return 0
    unknown = [g for g in args.groups if g not in GROUPS]
    if args.sample is not None and args.sample < 1:
        ap.error(f"--sample must be at least 1, got {args.sample}")
    if unknown:
        ap.error(f"unknown group {', '.join(unknown)}; choose from {', '.join(GROUPS)}")
    if not args.report:
        for g in args.groups or list(GROUPS):
            run(g, args.sample, args.retest)
    report()
    return 0


if __name__ == "__main__":
    sys.exit(main())
