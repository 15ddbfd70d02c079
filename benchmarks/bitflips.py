"""What a flipped bit does to a trace: single-bit flips at random places of a real trace, each read
back with ``read_trace`` (what every ``python -m replay`` command reads with).

    python benchmarks/bitflips.py [--flips 300] [--where chunks|anywhere] [--seed 0] [OVERRIDES...]
        (default run: env=pointenv env.layout=hard goals=3 lowlevel=scripted)

Each flip is one of: refused (a one-line ``TraceError``), warned (read, and the trace's warning
says it is corrupt), unchanged (read with no warning and the very same messages and metadata: the
bit was one no reader uses, e.g. padding of a length) or **silent** (read with no warning but
other content: the failure this measures; the target is 0).
"""

from __future__ import annotations

import argparse
import random
import sys
import tempfile
from pathlib import Path

from mcap.records import Chunk
from mcap.stream_reader import StreamReader

from ink.compose import compose
from ink.record import record
from ink.trace import TraceError, read_trace

DEFAULT = ["env=pointenv", "env.layout=hard", "goals=3", "lowlevel=scripted"]


def chunk_spans(path: Path) -> list[tuple[int, int]]:
    """The byte ranges of the file's chunk records."""
    spans, at = [], 0
    with open(path, "rb") as f:
        for rec in StreamReader(f, emit_chunks=True).records:
            end = f.tell()
            if isinstance(rec, Chunk):
                spans.append((at, end))
            at = end
    return spans


def content(trace) -> tuple:
    return ([(r.channel, r.message) for r in trace.records], trace.metadata)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--flips", type=int, default=300)
    ap.add_argument("--where", choices=["chunks", "anywhere"], default="chunks")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("overrides", nargs="*", default=DEFAULT)
    args = ap.parse_args()
    rng = random.Random(args.seed)
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "trace.mcap"
        record(compose(args.overrides), src)
        data = src.read_bytes()
        sound = content(read_trace(src))
        spans = chunk_spans(src) if args.where == "chunks" else [(0, len(data))]
        counts = {"refused": 0, "warned": 0, "unchanged": 0, "silent": 0}
        examples: list[str] = []
        bad = Path(tmp) / "flipped.mcap"
        for _ in range(args.flips):
            lo, hi = rng.choice(spans)
            at, bit = rng.randrange(lo, hi), rng.randrange(8)
            flipped = bytearray(data)
            flipped[at] ^= 1 << bit
            bad.write_bytes(flipped)
            try:
                trace = read_trace(bad)
            except TraceError:
                counts["refused"] += 1
                continue
            if trace.warning:
                counts["warned"] += 1
            elif content(trace) == sound:
                counts["unchanged"] += 1
            else:
                counts["silent"] += 1
                examples.append(f"byte {at} bit {bit}")
    print(f"{args.flips} single-bit flips {'inside chunks' if args.where == 'chunks' else 'anywhere in the file'} "
          f"of a {len(data)}-byte trace ({' '.join(args.overrides)}), seed {args.seed}:")
    for k, v in counts.items():
        print(f"  {k:<10} {v:>5}")
    if examples:
        print("  silent flips: " + ", ".join(examples[:10]))
    return 1 if counts["silent"] else 0


if __name__ == "__main__":
    sys.exit(main())
