"""Every reader on every hostile trace (issue 45; docs/security.md): the counts the issue's targets name.

    python benchmarks/hostile_traces.py                  every case (3 golden traces x 78 mutations x 7 readers)
    python benchmarks/hostile_traces.py --random 20      more seeded bit flips and cuts per trace
    python benchmarks/hostile_traces.py --bombs          also the SB3 zip bomb and the goals=10^12 trace, timed
    python benchmarks/hostile_traces.py --bases grid-dstar.mcap pointmaze-dstar.mcap antmaze-dstar.mcap

The cases and the checks are tests/hostile.py's (tests/test_security.py runs a sample of them):
each reader runs in this process with a canary module importable (on sys.path and in the working
directory) and a secret in the environment; a case fails on a traceback, the canary imported, the
secret in any output, a non-zero exit without a word, or a damaged / malformed trace read as
sound. Prints a table of cases and failures by mutation kind and reader, then each failure.
"""

from __future__ import annotations

import argparse
import collections
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tests.hostile import BASES, READERS, cases, hostile_environment, run_case  # noqa: E402


def bombs(work: Path) -> list[str]:
    """The zip bomb (refusal time, this process's peak memory) and the goals=10^12 trace (reproduce's time)."""
    import zipfile

    from ink.lowlevel import sb3

    bomb = work / "bomb.zip"
    with zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED) as z, z.open("policy.pth", "w", force_zip64=True) as f:
        block = bytes(1 << 20)
        for _ in range(1536):  # 1.5 GiB of zeros
            f.write(block)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t = time.perf_counter()
    try:
        sb3.read_policy(bomb)
        said = "read (not refused!)"
    except ValueError as exc:
        said = str(exc).split(": ", 1)[1][:80]
    seconds = time.perf_counter() - t
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    lines = [f"zip bomb ({bomb.stat().st_size / 1e6:.1f} MB zip, 1.5 GiB policy.pth): {said}; {seconds * 1000:.1f} ms, "
             f"process peak {peak / 1024:.0f} MB (it was {before / 1024:.0f} MB before)"]
    import yaml

    from ink.trace import TraceWriter, read_trace

    src = ROOT / "tests" / "data" / "golden" / "grid-dstar.mcap"
    t0 = read_trace(src)
    meta = {k: dict(v) for k, v in t0.metadata.items() if k != "ink"}
    data = yaml.safe_load(meta["config"]["yaml"])
    for goals, name in ((data["goals"], "as recorded"), (10 ** 12, "goals=10^12")):
        data["goals"] = goals
        meta["config"] = {"yaml": yaml.safe_dump(data)}
        out = work / f"goals-{goals}.mcap"
        with TraceWriter(out, metadata=meta) as w:
            for r in t0.records:
                w.emit(r.message)
        t = time.perf_counter()
        res = subprocess.run([sys.executable, "-m", "replay", "reproduce", str(out)], capture_output=True, text=True,
                             cwd=ROOT, timeout=600)
        lines.append(f"reproduce of the 3-goal trace, {name}: exit {res.returncode}, {time.perf_counter() - t:.1f} s, "
                     f"{res.stdout.splitlines()[1].strip() if len(res.stdout.splitlines()) > 1 else res.stderr.strip()}")
    return lines


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--random", type=int, default=10, help="seeded bit flips and as many cuts per golden trace (default 10)")
    ap.add_argument("--readers", nargs="+", default=list(READERS), choices=list(READERS))
    ap.add_argument("--bases", nargs="+", default=list(BASES), metavar="GOLDEN.mcap",
                    help=f"the golden traces mutated (default {' '.join(BASES)}; tests/data/golden/ has PointMaze "
                         "and AntMaze ones too)")
    ap.add_argument("--bombs", action="store_true", help="also time the zip bomb and the goals=10^12 trace")
    args = ap.parse_args()
    from tqdm import tqdm

    every = cases(args.seed, args.random, tuple(args.bases))
    work = Path(tempfile.mkdtemp(prefix="ink-hostile-"))
    counts: dict[tuple[str, str], list[int]] = collections.defaultdict(lambda: [0, 0])
    failures: list[str] = []
    codes: collections.Counter = collections.Counter()
    t = time.perf_counter()
    with hostile_environment(work) as canary:
        for case in tqdm(every, desc="hostile traces", unit="trace"):
            for reader in args.readers:
                out = run_case(case, reader, work, canary)
                counts[(case.kind, reader)][0] += 1
                codes[out.code] += 1
                if out.problems:
                    counts[(case.kind, reader)][1] += 1
                    failures.append(f"{case.name} | {reader} | exit {out.code} | {'; '.join(out.problems)}")
    seconds = time.perf_counter() - t
    kinds = sorted({k for k, _ in counts})
    print(f"{'kind':<10}" + "".join(f"{r:>11}" for r in args.readers) + f"{'all':>9}")
    for k in kinds:
        row = [counts[(k, r)] for r in args.readers]
        print(f"{k:<10}" + "".join(f"{n - f:>6}/{n:<4}" for n, f in row) + f"{sum(n for n, _ in row):>9}")
    total = sum(n for n, _ in counts.values())
    print(f"{total} (hostile trace x reader) cases in {seconds:.0f} s: {len(failures)} failed "
          f"(a traceback, the canary imported, the secret out, a damaged or malformed trace read as sound); "
          f"exit codes {dict(sorted(codes.items()))}")
    for f in failures:
        print(f"FAILED {f}")
    if args.bombs:
        for line in bombs(work):
            print(line)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
