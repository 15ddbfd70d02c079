#!/usr/bin/env bash
# Reproduce the symbolic table (issue 3) into benchmarks/results/. Takes about an hour on 2 cores.
set -euo pipefail
cd "$(dirname "$0")/.."
out=benchmarks/results
mkdir -p "$out"
python -m ink.bench symbolic --planner dstar exact --worlds h v --out "$out/dstar_exact.json"
python -m ink.bench symbolic --planner dstar --worlds hv --out "$out/dstar_hv.json"
python -m ink.bench symbolic --planner bwts --worlds h v hv --seeds 10 --jobs 2 \
  --set bwts.iterations=2000 --set bwts.rebuild_iterations=500 --out "$out/bwts.json"
for prior in 0.6 0.9 1.0; do
  python -m ink.bench symbolic --planner bamcp --worlds h v hv --seeds "${BAMCP_SEEDS:-3}" --jobs 2 \
    --set bamcp.prior=$prior --set bamcp.simulations=500 --out "$out/bamcp_$prior.json"
done
