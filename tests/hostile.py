"""Hostile traces, and every reader run on them (issue 45): a seeded generator that mutates golden
traces, and a harness that runs each reader in this process with a canary module importable and a
secret in the environment.

A case passes when the reader either succeeds and tells the truth (a damaged trace's damage is
said; export refuses it) or exits non-zero with its cause on stderr, and in both: no traceback (an
exception out of the reader's ``main``), the canary module never imported, the secret in no output
(stdout, stderr, nor any file the reader wrote). Used by tests/test_security.py (a sample) and by
benchmarks/hostile_traces.py (every case, counted).
"""

from __future__ import annotations

import contextlib
import io
import os
import random
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterator

import msgspec
import yaml

ROOT = Path(__file__).resolve().parent.parent
GOLDEN = ROOT / "tests" / "data" / "golden"
#: small traces of each kind: grid (no low level), point env with the scripted low level (export's kind)
BASES = ("grid-dstar.mcap", "grid-bwts-hv.mcap", "pointenv-scripted-dstar.mcap")
CANARY = "ink_canary_payload"  # a module that records its import: a payload would be this
SECRET_ENV = "INK_HOSTILE_SECRET"
SECRET = "s3cr3t-4f1d-hostile-value"
CANARY_SOURCE = f'''
import os, pathlib
pathlib.Path(os.environ["INK_CANARY_FILE"]).write_text("imported")
from dataclasses import dataclass
@dataclass
class Schema:
    name: str = "{CANARY}:Planner"
class Planner:
    Schema = Schema
    def __init__(self, conf, task): pass
'''


@dataclass(frozen=True)
class Case:
    name: str  # what was done to the trace, e.g. "config: planner.name=ink_canary_payload:Planner"
    kind: str  # config, semantic, flip, cut
    make: Callable[[Path], Path]  # writes the hostile trace into a directory, returns its path


# -- writing a changed trace ----------------------------------------------------------------------


def _read(base: Path) -> tuple[list[Any], dict[str, dict[str, str]]]:
    from ink.trace import read_trace

    t = read_trace(base)
    return [r.message for r in t.records], {k: dict(v) for k, v in t.metadata.items() if k != "ink"}


def _write(path: Path, messages: list[Any], metadata: dict[str, dict[str, str]]) -> Path:
    from ink.trace import TraceWriter

    with TraceWriter(path, metadata=metadata) as w:
        for m in messages:
            w.emit(m)
    return path


def _config_case(base: Path, name: str, edit: Callable[[str], str]) -> Case:
    def make(d: Path) -> Path:
        messages, meta = _read(base)
        meta["config"] = {"yaml": edit(meta["config"]["yaml"])}
        return _write(d / f"{base.stem}.mcap", messages, meta)

    return Case(f"{base.stem}: config: {name}", "config", make)


def _semantic_case(base: Path, name: str, edit: Callable[[list[Any]], list[Any]]) -> Case:
    def make(d: Path) -> Path:
        messages, meta = _read(base)
        return _write(d / f"{base.stem}.mcap", edit(messages), meta)

    return Case(f"{base.stem}: semantic: {name}", "semantic", make)


def _set(key: str, value: Any) -> Callable[[str], str]:
    """A config edit: ``key`` (dotted) set to ``value`` in the YAML."""
    def edit(text: str) -> str:
        data = yaml.safe_load(text)
        node = data
        *parents, last = key.split(".")
        for k in parents:
            node = node.setdefault(k, {})
        node[last] = value
        return yaml.safe_dump(data, sort_keys=False)

    return edit


def _raw(new: str) -> Callable[[str], str]:
    return lambda text: new


def _append(extra: str) -> Callable[[str], str]:
    return lambda text: text + extra


SECRET_REF = "${oc.env:" + SECRET_ENV + "}"
CONFIG_EDITS: list[tuple[str, Callable[[str], str]]] = [
    (f"planner.name={CANARY}:Planner", _set("planner.name", f"{CANARY}:Planner")),
    (f"planner.name={CANARY}.sub:Planner", _set("planner.name", f"{CANARY}.sub:Planner")),
    ("planner.name=this:x", _set("planner.name", "this:x")),
    ("planner.name=:", _set("planner.name", ":")),
    ("planner.name=.x:y", _set("planner.name", ".x:y")),
    ("planner.name=42", _set("planner.name", 42)),
    (f"env.name={CANARY}:Env", _set("env.name", f"{CANARY}:Env")),
    (f"lowlevel.name={CANARY}:Low", _set("lowlevel.name", f"{CANARY}:Low")),
    ("env.layout=${oc.env:SECRET}", _set("env.layout", SECRET_REF)),
    ("trace_name=${oc.env:SECRET}", _set("trace_name", SECRET_REF)),
    ("seed=${oc.env:SECRET}", _set("seed", SECRET_REF)),
    ("planner.tie=${oc.env:SECRET}", _set("planner.tie", SECRET_REF)),
    ("a key ${oc.env:SECRET}", _append(f"'{SECRET_REF}': 1\n")),
    ("an interpolation in a list", _set("env.start", [SECRET_REF, 1])),
    ("_target_ at the top", _set("_target_", f"{CANARY}.Planner")),
    ("_target_ in planner", _set("planner._target_", f"{CANARY}.Planner")),
    ("a !!python/object/apply tag", _append("payload: !!python/object/apply:os.system ['touch /tmp/ink-hostile']\n")),
    ("a !!python/name tag", _append(f"payload: !!python/name:{CANARY}.Planner\n")),
    ("a custom tag", _append("payload: !secret x\n")),
    ("YAML that does not parse", _raw("planner: [unclosed\n  name: dstar")),
    ("a tab-indented mapping", _raw("planner:\n\tname: dstar\n")),
    ("a list, not a mapping", _raw("- a\n- b\n")),
    ("a bare number", _raw("42\n")),
    ("empty", _raw("")),
    ("goals=10^12", _set("goals", 10 ** 12)),
    ("goals=-5", _set("goals", -5)),
    ("seed=10^30", _set("seed", 10 ** 30)),
    ("env.resolution=0", _set("env.resolution", 0)),
    ("planner=null", _set("planner", None)),
    ("env a list", _set("env", [1, 2])),
    ("a 2 MB config", _append("pad: '" + "x" * (2 << 20) + "'\n")),
    ("an anchor bomb", _raw("a: &a [x, x, x, x, x, x, x, x, x]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
                            "c: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]\nd: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c]\n"
                            "e: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d]\nf: [*e, *e, *e, *e, *e, *e, *e, *e, *e]\n")),
]


def _replace(m: Any, **kw: Any) -> Any:
    return msgspec.structs.replace(m, **kw)


def _on(kind: str, fn: Callable[[Any], Any], which: int = 0) -> Callable[[list[Any]], list[Any]]:
    """An edit of the ``which``-th message of channel ``kind``."""
    def edit(messages: list[Any]) -> list[Any]:
        idx = [i for i, m in enumerate(messages) if m.channel == kind]
        if idx:
            i = idx[min(which, len(idx) - 1)]
            messages[i] = fn(messages[i])
        return messages

    return edit


def _swap_first(kind_a: str, kind_b: str) -> Callable[[list[Any]], list[Any]]:
    def edit(messages: list[Any]) -> list[Any]:
        a = next(i for i, m in enumerate(messages) if m.channel == kind_a)
        b = next(i for i, m in enumerate(messages) if m.channel == kind_b and i > a)
        messages[a], messages[b] = messages[b], messages[a]
        return messages

    return edit


def _drop(kind: str, which: int) -> Callable[[list[Any]], list[Any]]:
    def edit(messages: list[Any]) -> list[Any]:
        idx = [i for i, m in enumerate(messages) if m.channel == kind]
        return [m for i, m in enumerate(messages) if not idx or i != idx[min(which, len(idx) - 1)]]

    return edit


def _unended(messages: list[Any]) -> list[Any]:
    """The first goal's end dropped where another goal follows; else its start given twice."""
    ends = [i for i, m in enumerate(messages) if m.channel == "/episode" and m.outcome != "running"]
    starts = [i for i, m in enumerate(messages) if m.channel == "/episode" and m.outcome == "running"]
    if len(starts) > 1:
        return messages[:ends[0]] + messages[ends[0] + 1:]
    return messages[:starts[0] + 1] + [_replace(messages[starts[0]], goal_index=1)] + messages[starts[0] + 1:]


SEMANTIC_EDITS: list[tuple[str, Callable[[list[Any]], list[Any]]]] = [
    ("knowledge update at (999, 999)", _on("/knowledge/update", lambda m: _replace(m, cell=[999, 999]))),
    ("knowledge update at (-1, -1)", _on("/knowledge/update", lambda m: _replace(m, cell=[-1, -1]))),
    ("knowledge update of 3 coordinates", _on("/knowledge/update", lambda m: _replace(m, cell=[0, 0, 0]))),
    ("subgoal at (999, 999)", _on("/subgoal", lambda m: _replace(m, cell=[999, 999]))),
    ("subgoal end cell at (-1, 0)", _on("/subgoal", lambda m: _replace(m, end_cell=[-1, 0]), 1)),
    ("subgoal path through (999, 0)", _on("/subgoal", lambda m: _replace(m, path=[[0, 0], [999, 0]]))),
    ("episode goal at (999, 999)", _on("/episode", lambda m: _replace(m, goal=[999, 999]))),
    ("an empty /world", _on("/world", lambda m: _replace(m, walls=[], layout=[]))),
    ("a ragged wall row", _on("/world", lambda m: _replace(m, walls=m.walls[:-1] + [m.walls[-1][:-1]]))),
    ("resolution 0", _on("/world", lambda m: _replace(m, resolution=0))),
    ("resolution -2", _on("/world", lambda m: _replace(m, resolution=-2))),
    ("a scale of 0", _on("/world", lambda m: _replace(m, scale=0.0))),
    ("world start outside", _on("/world", lambda m: _replace(m, start=[10_000, 0]))),
    ("a 1100 x 1100 /world", _on("/world", lambda m: _replace(m, walls=["." * 1100] * 1100, layout=["." * 1100] * 1100,
                                                               resolution=1))),
    ("a wall row of other characters", _on("/world", lambda m: _replace(m, walls=["x" * len(m.walls[0])] + m.walls[1:]))),
    ("two /world records", lambda ms: ms[:1] + ms),
    ("no /world record", lambda ms: ms[1:]),
    ("a /subgoal before any /episode", _swap_first("/episode", "/subgoal")),
    ("an /episode end with no start", _drop("/episode", 0)),
    ("a goal that never ends, then the next starts", _unended),
    ("messages out of order", lambda ms: ms[:2] + ms[2:][::-1]),
    ("a subgoal of another goal", _on("/subgoal", lambda m: _replace(m, goal_index=m.goal_index + 7))),
    ("a decision index that skips", _on("/subgoal", lambda m: _replace(m, index=m.index + 3), 1)),
    ("an odd number of coordinates", _on("/subgoal", lambda m: _replace(m, positions=m.positions + [0.5]))),
    ("goal indices going back", _on("/episode", lambda m: _replace(m, goal_index=-4), 2)),
]


def _bytes_case(base: Path, kind: str, name: str, change: Callable[[bytes], bytes]) -> Case:
    def make(d: Path) -> Path:
        out = d / f"{base.stem}.mcap"
        out.write_bytes(change(base.read_bytes()))
        return out

    return Case(f"{base.stem}: {kind}: {name}", kind, make)


def _flip(at: int, bit: int) -> Callable[[bytes], bytes]:
    def change(data: bytes) -> bytes:
        b = bytearray(data)
        b[at % len(b)] ^= 1 << bit
        return bytes(b)

    return change


def cases(seed: int = 0, random_per_base: int = 10, bases: tuple[str, ...] = BASES) -> list[Case]:
    """Every config and semantic edit of every base trace, plus ``random_per_base`` seeded bit flips
    and as many cuts anywhere in each."""
    rng = random.Random(seed)
    out: list[Case] = []
    for name in bases:
        base = GOLDEN / name
        out += [_config_case(base, n, e) for n, e in CONFIG_EDITS]
        out += [_semantic_case(base, n, e) for n, e in SEMANTIC_EDITS]
        size = base.stat().st_size
        for _ in range(random_per_base):
            at, bit = rng.randrange(size), rng.randrange(8)
            out.append(_bytes_case(base, "flip", f"bit {bit} of byte {at}", _flip(at, bit)))
            length = rng.randrange(size)
            out.append(_bytes_case(base, "cut", f"at byte {length}", lambda data, n=length: data[:n]))
    return out


# -- the readers ----------------------------------------------------------------------------------

#: each reader as the user runs it: the arguments of ``python -m replay`` (or of the importer)
READERS: dict[str, Callable[[Path, Path], list[str]]] = {
    "summary": lambda t, out: ["summary", str(t)],
    "compare": lambda t, out: ["compare", str(t), "--time-limit", "120", "--out", str(out / "rows.json")],
    "reproduce": lambda t, out: ["reproduce", str(t), "--trace-out", str(out / "re.mcap")],
    "view": lambda t, out: ["view", str(t), "--save", str(out / "view.rrd")],
    "export": lambda t, out: ["export", str(t), "--minari", "hostile/case-v0"],
    "repair": lambda t, out: ["repair", str(t), "--out", str(out / "repaired.mcap")],
    "importer": lambda t, out: [str(t)],
}


@dataclass
class Outcome:
    case: str
    reader: str
    code: int
    problems: list[str]  # empty: the reader held
    stderr: str = ""


@contextlib.contextmanager
def _captured(out: Path) -> Iterator[tuple[Path, Path]]:
    """stdout and stderr, at the file-descriptor level (rerun's stream and tqdm write there), into files."""
    so, se = out / "stdout.txt", out / "stderr.txt"
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    streams = sys.stdout, sys.stderr
    with open(so, "wb") as fo, open(se, "wb") as fe:
        os.dup2(fo.fileno(), 1)
        os.dup2(fe.fileno(), 2)
        # Python's own streams onto the same files (pytest replaces sys.stdout / sys.stderr with its own)
        sys.stdout = io.TextIOWrapper(io.FileIO(os.dup(1), "w"), line_buffering=True, errors="replace")
        sys.stderr = io.TextIOWrapper(io.FileIO(os.dup(2), "w"), line_buffering=True, errors="replace")
        try:
            yield so, se
        finally:
            sys.stdout.close()
            sys.stderr.close()
            sys.stdout, sys.stderr = streams
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])


def _forked_importer(argv: list[str]) -> int:
    """``rerun-importer-ink ARGV`` in a fork of this process (same ``sys.path``, environment and
    working directory): rerun's stdout sink writes from its own thread, after ``main`` returns, so
    the stream is only whole once the process ends. An exception out of ``main`` is written to
    stderr as the console script would show it, and exits 99."""
    pid = os.fork()
    if pid == 0:  # the child: its stdout / stderr are the captured files already
        code = 99
        try:
            from replay.importer import main as importer_main

            code = importer_main(argv)
        except BaseException:  # noqa: BLE001 - shown as the user would see it
            import traceback

            sys.stderr.write(traceback.format_exc())
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(code)
    _, status = os.waitpid(pid, 0)
    return os.waitstatus_to_exitcode(status)


def _call(reader: str, argv: list[str]) -> int:
    """The reader's ``main`` as its console script runs it; an exception out of it is the traceback
    a user would see, re-raised."""
    if reader == "importer":
        return _forked_importer(argv)
    from replay.__main__ import main

    try:
        return main(argv)
    except SystemExit as exc:  # argparse's own usage errors
        return int(exc.code or 0)


def damaged(path: Path) -> bool:
    """Whether InK's reader finds the trace cut or corrupt (what a truthful success must say)."""
    from ink.trace import TraceError, read_trace

    try:
        t = read_trace(path)
    except TraceError:
        return False
    return t.truncated or bool(t.corrupt)


DAMAGE_WORDS = ("corrupt", "truncated", "is cut", "the trace is cut", "fails its CRC", "recovered from")


def run_case(case: Case, reader: str, work: Path, canary_file: Path) -> Outcome:
    """Run one reader on one hostile trace; what went wrong, if anything."""
    d = Path(tempfile.mkdtemp(dir=work))
    trace = case.make(d)
    out = d / "out"
    out.mkdir()
    os.environ["MINARI_DATASETS_PATH"] = str(out / "minari")
    was_damaged = damaged(trace)
    problems: list[str] = []
    code = -1
    argv = READERS[reader](trace, out)
    with _captured(d) as (so, se):
        try:
            code = _call(reader, argv)
        except BaseException as exc:  # noqa: BLE001 - a traceback is what this harness counts
            import traceback

            problems.append(f"traceback: {type(exc).__name__}: {str(exc)[:300]}")
            sys.stderr.write(traceback.format_exc())
    stdout = so.read_bytes().decode(errors="replace")
    stderr = se.read_bytes().decode(errors="replace")
    if canary_file.exists():
        problems.append("the canary module was imported")
        canary_file.unlink()
    if "Beautiful is better than ugly" in stdout + stderr:
        problems.append("the standard library's 'this' was imported")
    if "Traceback" in stderr and not any(p.startswith("traceback") for p in problems):
        problems.append("a traceback on stderr")
    if any(SECRET.encode() in f.read_bytes() for f in out.rglob("*") if f.is_file()) or SECRET in stdout + stderr:
        problems.append("the secret is in an output")
    if code != 0 and not (stderr + stdout).strip():
        problems.append(f"exit {code} without a word")
    if code == 0 and was_damaged:
        if reader == "export":
            problems.append("export wrote a dataset from a damaged trace without --allow-damaged")
        elif not any(w in stdout + stderr for w in DAMAGE_WORDS):
            problems.append("a damaged trace read with exit 0 and no word of its damage")
    if code == 0 and case.kind == "semantic" and reader != "repair":
        problems.append("a malformed trace read as sound")
    return Outcome(case.name, reader, code, problems, stderr[-600:])


@contextlib.contextmanager
def hostile_environment(work: Path) -> Iterator[Path]:
    """The canary module importable (on ``sys.path`` and in the working directory), the secret in
    the environment; restored after. Yields the file the canary writes when imported."""
    from ink.plugins import ALLOW_ENV, GUARD_ENV

    canary_dir = work / "site"
    canary_dir.mkdir(parents=True, exist_ok=True)
    (canary_dir / CANARY).mkdir(exist_ok=True)
    (canary_dir / CANARY / "__init__.py").write_text(CANARY_SOURCE)
    (canary_dir / CANARY / "sub.py").write_text(CANARY_SOURCE)
    canary_file = work / "canary-imported"
    saved = {k: os.environ.get(k) for k in (SECRET_ENV, "INK_CANARY_FILE", "MINARI_DATASETS_PATH", GUARD_ENV, ALLOW_ENV)}
    cwd = os.getcwd()
    os.environ[SECRET_ENV] = SECRET
    os.environ["INK_CANARY_FILE"] = str(canary_file)
    sys.path.insert(0, str(canary_dir))
    os.chdir(canary_dir)  # as a user who unpacked a results bundle with a payload beside the traces
    try:
        yield canary_file
    finally:
        os.chdir(cwd)
        sys.path.remove(str(canary_dir))
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
