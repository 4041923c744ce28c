#!/usr/bin/env bash
# Turned entries on clean ramps (issue 21): approach trials of ROBOT across smooth 12, 17 and 22 deg
# ramps (10 x 10 m at 0.05 m, rising east from x = 1 m) from tile 7,6 in 7 directions (up E, down W,
# across N, and NE, SE, NW, SW), each entered straight and turned -45 and +45 deg, 63 trials. Prints
# the failures and "ROBOT: K of 63 reached". Measured 2026-12-18 (models/README.md, bspl5): bspl5 46,
# asguard 59 (20 s each on 2 cores). Usage: bench/ramp_turns.sh [ROBOT] [OUT_DIR]
set -euo pipefail
robot=${1:-bspl5} out=${2:-$(mktemp -d)}
travsim=${TRAVSIM:-build/src/cli/travsim}
mkdir -p "$out"
reached=0 total=0
for slope in 12 17 22; do
  ramp="$out/ramp$slope.tif"
  [ -f "$ramp" ] || "$travsim" terrain generate --kind ramp --size-m 10,10 --slope-deg "$slope" --at-m 1 -o "$ramp" > /dev/null
  for dir in E W N NE SE NW SW; do
    for turn in -45 0 45; do
      outcome=$("$travsim" trial --robot "$robot" --terrain "$ramp" --tile 7,6 --dir "$dir" --seed 1 --approach-m 0.3 \
                  --approach-turn-deg "$turn" --json | sed -n 's/^ *"outcome": *"\([a-z_]*\)".*/\1/p')
      total=$((total + 1))
      if [ "$outcome" = success ]; then reached=$((reached + 1)); else echo "${slope} deg $dir entered $turn deg: $outcome"; fi
    done
  done
done
echo "$robot: $reached of $total reached"
