"""What a SIGKILL loses: the messages a killed run had emitted that its trace does not hold, and
how old the oldest of them was at the kill.

    python benchmarks/kill_loss.py [--kills 20] [OVERRIDES...]
        (default: env=pointenv env.layout=hard goals=100000 lowlevel=scripted)

Each trial runs ``ink.run.record`` (what ``python -m ink.run`` runs) in a child process whose
extra sink appends each message's emission time to a side file, and SIGKILLs it at a random moment
1-4 s after its trace appeared. The killed trace is read back: messages past the ones it holds
were lost; their oldest emission time against the kill is the loss window.
"""

from __future__ import annotations

import argparse
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ink.trace import read_trace

DEFAULT = ["env=pointenv", "env.layout=hard", "goals=100000", "lowlevel=scripted"]
CHILD = """
import os, sys, time
from pathlib import Path
from ink.compose import compose
from ink.record import record
fd = os.open(sys.argv[1], os.O_WRONLY | os.O_CREAT | os.O_APPEND)
record(compose(sys.argv[3:]), Path(sys.argv[2]), lambda msg: os.write(fd, b"%.6f\\n" % time.time()))
"""


def trial(overrides: list[str], tmp: Path, delay: float) -> tuple[int, int, float]:
    """(messages emitted, messages in the killed trace, age of the oldest lost message at the kill)."""
    times, trace = tmp / "times.txt", tmp / "trace.mcap"
    proc = subprocess.Popen([sys.executable, "-c", CHILD, str(times), str(trace), *overrides],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while not trace.exists() and time.monotonic() < deadline:
        time.sleep(0.005)
    time.sleep(delay)
    proc.send_signal(signal.SIGKILL)
    killed = time.time()
    proc.wait()
    emitted = [float(t) for t in times.read_text().split()] if times.exists() else []
    kept = len(read_trace(trace).records)
    return len(emitted), kept, (killed - emitted[kept]) if kept < len(emitted) else 0.0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("overrides", nargs="*", default=DEFAULT)
    ap.add_argument("--kills", type=int, default=20)
    args = ap.parse_args()
    rng = random.Random(0)
    rows = []
    for _ in range(args.kills):
        with tempfile.TemporaryDirectory() as tmp:
            rows.append(trial(args.overrides, Path(tmp), rng.uniform(1.0, 4.0)))
    emitted, kept, age = (np.array(c) for c in zip(*rows))
    lost = emitted - kept
    print(f"run: python -m ink.run {' '.join(args.overrides)}")
    print(f"{args.kills} SIGKILLs at 1-4 s after the trace appeared: messages lost per kill median {int(np.median(lost))}, "
          f"max {int(lost.max())} (of median {int(np.median(emitted))} emitted)")
    print(f"oldest lost message's age at the kill: mean {age.mean():.3f} s, median {np.median(age):.3f} s, "
          f"max {age.max():.3f} s")


if __name__ == "__main__":
    main()
