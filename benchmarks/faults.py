"""Issue 46's cases, each through the user's command: what it prints now, its exit status, whether
a traceback or a partial file was left, and (for the killed sweep parents) the processes left 10 s
after the parent's death.

    python benchmarks/faults.py [--out benchmarks/results/faults.json] [--no-ray]

The full-disk cases need a tmpfs mount (root); without one they are listed as skipped. Each row:
the case, the command, the exit status, the first line of stderr, and ``ok`` (the expected status,
no traceback, nothing partial left).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "data" / "golden"
PY = sys.executable


@dataclass
class Case:
    case: str
    command: str
    exit: int | None
    said: str
    ok: bool
    note: str = ""


def run(args: list[str], env: dict | None = None, cwd: Path = ROOT, timeout: int = 300) -> subprocess.CompletedProcess:
    return subprocess.run(args, cwd=cwd, env={**os.environ, **(env or {})}, capture_output=True, text=True, timeout=timeout)


def said(res: subprocess.CompletedProcess) -> str:
    lines = [ln.strip() for ln in res.stderr.replace("\r", "\n").splitlines()]
    lines = [ln for ln in lines if ln and not ln.startswith(("[20", "replay compare:"))]
    lines = [ln for ln in lines if "error" in ln or "note:" in ln] or lines
    return lines[0][:220] if lines else (res.stdout.strip().splitlines() or [""])[-1][:220]


def case(name: str, args: list[str], want: int | tuple[int, ...], needle: str = "", check=None, **kw) -> Case:
    res = run(args, **kw)
    wants = want if isinstance(want, tuple) else (want,)
    ok = res.returncode in wants and "Traceback" not in res.stderr and needle in res.stderr + res.stdout
    note = ""
    if check is not None:
        extra = check()
        ok, note = ok and not extra, extra
    shown = " ".join(shlex.quote(a) for a in args).replace(PY, "python").replace(str(ROOT) + "/", "")
    return Case(name, shown, res.returncode, said(res), ok, note)


def tmpfs(path: Path, size: str) -> bool:
    path.mkdir(parents=True, exist_ok=True)
    return run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)]).returncode == 0


def full_disk_cases(tmp: Path) -> list[Case]:
    disk = tmp / "full"
    if not tmpfs(disk, "300k"):
        return [Case("full disk", "(a 300 kB tmpfs)", None, "skipped: no tmpfs mount here (not root)", True)]
    try:
        run(["dd", "if=/dev/zero", f"of={disk / 'fill'}", "bs=1k", "count=294"])
        g = str(GOLDEN / "grid-dstar.mcap")
        cut = tmp / "cut.mcap"
        data = (GOLDEN / "pointenv-dstar.mcap").read_bytes()
        cut.write_bytes(data[: len(data) // 2])

        def nothing_left() -> str:
            left = sorted(p.name for p in disk.iterdir() if p.name not in ("fill", "minari"))
            return f"left on the disk: {left}" if left else ""

        out = []
        for name, args in (("repair --out", ["repair", str(cut), "--out", str(disk / "rep.mcap")]),
                           ("compare --out", ["compare", g, "--planners", "dstar", "--out", str(disk / "rows.json")]),
                           ("compare --plot", ["compare", g, "--planners", "dstar", "--plot", str(disk / "x.png")]),
                           ("view --save", ["view", g, "--save", str(disk / "out.rrd")]),
                           ("reproduce --trace-out", ["reproduce", g, "--trace-out", str(disk / "re.mcap")])):
            out.append(case(f"full disk: {name}", [PY, "-m", "replay", *args], 6, "disk full", nothing_left))
        importer = subprocess.run(f"{shlex.quote(PY)} -m replay.importer {shlex.quote(g)} > {disk / 'imp.rrd'}",
                                  shell=True, cwd=ROOT, capture_output=True, text=True, timeout=120)
        left = (disk / "imp.rrd").stat().st_size if (disk / "imp.rrd").exists() else 0
        (disk / "imp.rrd").unlink(missing_ok=True)
        out.append(Case("full disk: rerun-importer-ink T > FULL/imp.rrd", f"rerun-importer-ink {g} > FULL/imp.rrd",
                        importer.returncode, said(importer), importer.returncode != 0 and "Traceback" not in importer.stderr,
                        f"{left} bytes reached the shell's file before the disk filled (the shell made it, not InK)"))
        out.append(case("full disk: export to a full MINARI_DATASETS_PATH",
                        [PY, "-m", "replay", "export", str(GOLDEN / "pointenv-dstar.mcap"), "--minari", "full/x-v0"], 6,
                        "disk full", nothing_left, env={"MINARI_DATASETS_PATH": str(disk / "minari")}))
        return out
    finally:
        run(["umount", str(disk)])


def export_race(tmp: Path) -> list[Case]:
    env = {**os.environ, "MINARI_DATASETS_PATH": str(tmp / "minari")}
    t = str(GOLDEN / "pointenv-dstar.mcap")
    procs = [subprocess.Popen([PY, "-m", "replay", "export", t, "--minari", "race/p-v0"], cwd=ROOT, env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    results = [(p.wait(300), p.communicate()[1]) for p in procs]
    load = run([PY, "-c", "import minari; d = minari.load_dataset('race/p-v0'); print(d.total_episodes)"], env=env)
    codes = sorted(c for c, _ in results)
    lost = [e for c, e in results if c][:1]
    return [Case("two exports of one id at once", "replay export T --minari race/p-v0  (twice, at once)", codes[-1],
                 (lost[0].strip().splitlines() or [""])[0][:220] if lost else "",
                 codes == [0, 2] and load.returncode == 0 and not any("Traceback" in e for _, e in results),
                 f"exits {codes}; minari.load_dataset: {load.stdout.strip() or load.stderr.strip()[-120:]} episodes")]


def killed_export(tmp: Path) -> list[Case]:
    env = {**os.environ, "MINARI_DATASETS_PATH": str(tmp / "minari2")}
    src = tmp / "many"
    src.mkdir()
    for i in range(30):
        (src / f"{i}.mcap").write_bytes((GOLDEN / "pointenv-dstar.mcap").read_bytes())
    p = subprocess.Popen([PY, "-m", "replay", "export", str(src), "--minari", "sig/x-v0"], cwd=ROOT, env=env,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not list((tmp / "minari2").rglob("*.ink-export*")):
        time.sleep(0.05)
    time.sleep(1.0)
    p.kill()
    p.wait()
    load = run([PY, "-c", "import minari; minari.load_dataset('sig/x-v0')"], env=env)
    again = run([PY, "-m", "replay", "export", str(GOLDEN / "pointenv-dstar.mcap"), "--minari", "sig/x-v0"], env=env)
    return [Case("SIGKILL during export DIR --minari sig/x-v0", "replay export DIR --minari sig/x-v0; kill -9 after 1 s",
                 -9, "(killed)", load.returncode != 0 and again.returncode == 0,
                 f"load_dataset after the kill: exit {load.returncode} (refuses); the next export: exit {again.returncode}")]


def _ps() -> dict[int, int]:
    rows = subprocess.run(["ps", "-A", "-o", "pid=", "-o", "ppid="], capture_output=True, text=True).stdout.split("\n")
    return {int(a): int(b) for a, b in (r.split() for r in rows if r.strip())}


def _tree(root: int) -> set[int]:
    table, out, todo = _ps(), set(), [root]
    while todo:
        parent = todo.pop()
        for pid, ppid in table.items():
            if ppid == parent and pid not in out:
                out.add(pid)
                todo.append(pid)
    return out


SWEEP = ["seed=0,1,2,3", "env=pointenv", "env.layout=hard", "goals=5000"]


def _running(logs: Path, n: int, limit: float = 240) -> bool:
    deadline = time.monotonic() + limit
    while time.monotonic() < deadline:
        marks = list(logs.glob("multirun/*/*/*/.ink-job"))
        if len(marks) >= n and all((m.parent / "trace.mcap").exists() for m in marks):
            return True
        time.sleep(0.2)
    return False


def sweep_signals(tmp: Path, ray: bool) -> list[Case]:
    launchers = [("joblib", ["hydra/launcher=joblib", "hydra.launcher.n_jobs=2"], 2)]
    if ray:
        launchers.append(("ray", ["hydra/launcher=ray", "+hydra.launcher.ray.init.num_cpus=2"], 2))
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0", "RAY_ENABLE_UV_RUN_RUNTIME_ENV": "0"}
    out = []
    for name, flags, n in launchers:
        for sig in (signal.SIGTERM, signal.SIGKILL):
            logs = tmp / f"sweep-{name}-{sig.name}"
            args = [PY, "-m", "ink.run", "-m", *flags, *SWEEP, f"logs_dir={logs}"]
            p = subprocess.Popen(args, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                 start_new_session=True)
            if not _running(logs, n):
                p.kill()
                out.append(Case(f"{sig.name} to a {name} sweep's parent", "", None, "its jobs never ran", False))
                continue
            tree = _tree(p.pid)
            p.send_signal(sig)
            _, err = p.communicate(timeout=180)
            t_dead = time.monotonic()
            time.sleep(max(0.0, 10 - (time.monotonic() - t_dead)))
            left = tree & set(_ps())
            for pid in left:
                os.kill(pid, signal.SIGKILL)
            ends = [json.loads(f.read_text()) for f in logs.glob("multirun/*/*/*/exit.json")]
            traces = sorted(logs.glob("multirun/*/*/*/trace.mcap"))
            from ink.trace import read_trace

            closed = sum(1 for t in traces if not read_trace(t).truncated)
            started = sum(1 for e in ends if e.get("ran", True))
            want = 143 if sig == signal.SIGTERM else -9
            lines = [ln for ln in err.splitlines() if ln.startswith("interrupted by") and "the sweep" in ln]
            out.append(Case(f"{sig.name} to a {name} sweep's parent while 2 of 4 jobs run",
                            f"python -m ink.run -m {' '.join(flags)} {' '.join(SWEEP)}; kill -{sig.name[3:]} PARENT",
                            p.returncode, lines[0][:220] if lines else "(killed: says nothing)",
                            p.returncode == want and not left and "Traceback" not in err and closed == len(traces),
                            f"{len(tree)} processes below the parent, {len(left)} left 10 s after; jobs started "
                            f"{started}, traces {len(traces)} (closed, indexed: {closed})"))
    return out


def input_cases(tmp: Path) -> list[Case]:
    logs = f"logs_dir={tmp / 'inputs'}"
    g = str(GOLDEN / "grid-dstar.mcap")
    r = [PY, "-m", "ink.run"]
    cases = [
        ("logs_dir= (empty)", r + ["logs_dir="], 2, "logs_dir"),
        ("planner=bamcp planner.prior=0", r + ["planner=bamcp", "planner.prior=0", logs], 2, "planner.prior"),
        ("exact seconds_budget=0.001 on hv", r + ["planner=exact", "planner.belief=hv", "planner.seconds_budget=0.001", logs], 2,
         "budget of 0.001 s"),
        ("planner.sparse_beyond=-3", r + ["planner=bwts", "planner.sparse_beyond=-3", logs], 2, "planner.sparse_beyond"),
        ("planner.c_e=inf", r + ["planner=bwts", "planner.c_e=inf", logs], 2, "planner.c_e"),
        ("planner.offsets=[1000]", r + ["planner=bwts", "planner.offsets=[1000]", logs], 2, "planner.offsets"),
        ("planner.margin=1000", r + ["planner=bwts", "planner.margin=1000", logs], 2, "planner.margin"),
        ("env.noise=1e9", r + ["env=pointenv", "env.noise=1e9", logs], 2, "env.noise"),
        ("bench symbolic --start 0 0 --goal 0 0", [PY, "-m", "ink.bench", "symbolic", "--start", "0", "0", "--goal", "0", "0"], 2,
         "--start"),
        ("bench continuous --goals -1", [PY, "-m", "ink.bench", "continuous", "--goals", "-1"], 2, "--goals"),
        ("compare --time-limit -1", [PY, "-m", "replay", "compare", g, "--planners", "dstar", "--time-limit", "-1"], 2,
         "--time-limit"),
        ("ink.train name=a/b", [PY, "-m", "ink.train", "name=a/b", logs], 2, "name"),
        ("ink.train name=../../x", [PY, "-m", "ink.train", "name=../../x", logs], 2, "name"),
        ("a plug-in option error ends as a built-in's", r + ["planner=lrta", "planner.weight=3", logs], 2, "(no trace written"),
        ("replay compare tests/data/golden/*.mcap --planners dstar (the docs' example; a SoRB trace among them)",
         [PY, "-m", "replay", "compare", *sorted(str(p) for p in GOLDEN.glob("*.mcap")), "--planners", "dstar"], 0,
         "does not plan on the knowledge map"),
    ]
    out = [case(n, a, w, needle) for n, a, w, needle in cases]
    basic = case("a basic sweep announces its directory", r + ["-m", "seed=0,1", "env.world=v:4:2", logs], 0,
                 "sweep output dir : ")
    out.append(basic)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=None, help="also write the rows as JSON")
    ap.add_argument("--no-ray", action="store_true", help="leave the Ray launcher's cases out")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        rows: list[Case] = []
        for part in (input_cases, full_disk_cases, export_race, killed_export, lambda t: sweep_signals(t, not a.no_ray)):
            rows += part(tmp)
            for row in rows[-1:]:
                print(f"... {row.case}: {'ok' if row.ok else 'NOT OK'}", file=sys.stderr, flush=True)
    for row in rows:
        print(f"{'ok    ' if row.ok else 'NOT OK'} {row.case}\n       $ {row.command}\n       exit {row.exit}: {row.said}"
              + (f"\n       {row.note}" if row.note else ""))
    failed = [r for r in rows if not r.ok]
    print(f"\n{len(rows)} cases, {len(failed)} not ok")
    if a.out:
        from ink.output import write_text

        write_text(a.out, json.dumps([asdict(r) for r in rows], indent=1))
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
