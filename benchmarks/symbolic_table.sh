#!/usr/bin/env bash
# Reproduce the symbolic table into benchmarks/results/. Every planner runs on conf/'s defaults
# (as `python -m ink.run` does); BAMCP dominates: ~40 min per prior at 3 seeds on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
out=benchmarks/results
mkdir -p "$out"
python -m ink.bench symbolic --planner dstar exact --worlds h v --out "$out/dstar_exact.json"
python -m ink.bench symbolic --planner exact --worlds hv --out "$out/exact_hv.json"   # C* = 26.90625, ~9 s
python -m ink.bench symbolic --planner dstar --worlds hv --out "$out/dstar_hv.json"
python -m ink.bench symbolic --planner bwts --worlds h v hv --seeds 10 --jobs 2 --out "$out/bwts.json"
python -m ink.bench symbolic --planner bamcp --worlds h v hv --seeds 2 --jobs 2 --out "$out/bamcp_random.json"
python -m ink.bench symbolic --planner bamcp --worlds h v hv --seeds 3 --set bamcp.rollout=shortest \
  --out "$out/bamcp_shortest.json"
# the older rows (transitions=cell, before the BAMCP review):
for prior in 0.6 0.9 1.0; do
  # the reported table used 3 seeds for prior 0.6 and 1 seed (BAMCP_SEEDS=1) for 0.9 and 1.0
  python -m ink.bench symbolic --planner bamcp --worlds h v hv --seeds "${BAMCP_SEEDS:-3}" --jobs 2 \
    --set bamcp.prior=$prior --set bamcp.transitions=cell --out "$out/bamcp_$prior.json"
done
