#!/usr/bin/env bash
# The rerun screenshots in docs/replay.md, taken with the real viewer on a virtual screen:
#   apt-get install xvfb xauth xdotool mesa-vulkan-drivers    (Debian's packages)
#   bash benchmarks/screenshots.sh [OUT_DIR]                  (default docs/img)
# Each run is recorded with `python -m ink.run`, opened as it is (`rerun RUN.mcap`: rerun's own importer
# draws its visual channels), and drawn with `rerun-importer-ink` (rerun's importer
# protocol: the recording `python -m replay view --save` writes) or `python -m replay compare --save`,
# opened with `rerun FILE.rrd --screenshot-to`. The view plays its whole run in 0.02 s
# (`--play-seconds`), so the shot shows the end of the run; the pointer is kept on the menu bar,
# where hovering shows no tooltip.
set -euo pipefail
out=${1:-docs/img}
work=$(mktemp -d)
mkdir -p "$out"
Xvfb :77 -screen 0 3000x2000x24 >/dev/null 2>&1 & xvfb=$!
sleep 2
export DISPLAY=:77
(while true; do xdotool mousemove 1 1 2>/dev/null; sleep 0.3; done) & pointer=$!
trap 'kill $pointer $xvfb 2>/dev/null || true; rm -rf "$work"' EXIT

run() {  # NAME OVERRIDES...
  local name=$1; shift
  python -m ink.run "$@" logs_dir="$work/logs" trace_name="$name.mcap" hydra.run.dir="$work/$name" >/dev/null || true
}
shot() {  # RRD PNG
  timeout 300 rerun "$1" --screenshot-to "$2" --window-size 1600x1000 >/dev/null 2>&1
  echo "wrote $2"
}

# a maze the ant was never trained in (held out): a zigzag of three corridors
printf '%s\n' '# a zigzag (held out: no low level was trained in it)' '.....' '####.' '.....' '.####' '.....' > "$work/zigzag.txt"
run grid planner=bwts planner.belief=hv env.world=v:4:2
run pointenv env=pointenv env.layout=hard goals=3
run antmaze planner=bwts env=antmaze
run gr_large env=antmaze env.layout=gr_large            # InK-D*, the standard pair, the default seed (it falls: #35)
run four_rooms_10 env=pointenv env.layout=four_rooms goals=10
run hard_75 env=pointenv env.layout=hard goals=75
run zigzag_ant env=antmaze env.layout="$work/zigzag.txt"
for p in dstar bwts; do run "fr-$p" planner=$p env=pointenv env.layout=four_rooms seed=3; done
for name in grid pointenv antmaze gr_large four_rooms_10 hard_75 zigzag_ant; do
  rerun-importer-ink "$work/$name/$name.mcap" --play-seconds 0.02 > "$work/$name.rrd"
  shot "$work/$name.rrd" "$out/replay_$name.png"
done
# rerun's own MCAP importer on the trace itself (its visual channels; no InK code): the viewer opens at the first step
shot "$work/hard_75/hard_75.mcap" "$out/rerun_native_hard_75.png"
shot "$work/antmaze/antmaze.mcap" "$out/rerun_native_antmaze.png"
python -m replay compare "$work"/fr-*/fr-*.mcap --planners dstar bwts --modes closed_loop --view \
  --save "$work/compare.rrd" >/dev/null 2>&1
shot "$work/compare.rrd" "$out/replay_compare.png"
