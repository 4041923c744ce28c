#!/usr/bin/env bash
# How often a robot fails while driving over ground its own map rates safe (issue 21): paths planned
# on a pipeline's calibrated model over edges >= 0.97 only, on the pipeline's training terrain, 100
# seeded pairs per seed (default 7 8 9 10 11 12), replayed in MuJoCo; prints the paths, the
# transitions driven, the failures by outcome and the failures per transition. A path of n
# transitions is reached at best (1 - rate)^n, so this floor decides how long a path can pass a path
# bar (0.9 over 30 transitions needs <= 0.35 %). Measured 2026-12-18 on the demo's maps (1 min a robot,
# 2 cores): summit_xl 1 / 2686 (0.04 %), asguard 2 / 5258 (0.04 %), tradr 7 / 2953 (0.24 %),
# asguard_coop 1 / 132, bspl5 30 / 3252 (0.92 %, 28 of them tips while walking).
# Usage: bench/in_motion.sh PIPELINE_DIR ROBOT [SEED...]   (TRAVSIM=path picks the binary)
set -euo pipefail
dir=${1:?usage: bench/in_motion.sh PIPELINE_DIR ROBOT [SEED...]} robot=${2:?robot name}
shift 2
seeds=("$@")
[ ${#seeds[@]} -gt 0 ] || seeds=(7 8 9 10 11 12)
travsim=${TRAVSIM:-build/src/cli/travsim}
model="$dir/$robot/model_forest_calibrated.json"
[ -f "$model" ] || model="$dir/$robot/model_forest.json"
out=$(mktemp -d)
for seed in "${seeds[@]}"; do
  "$travsim" validate --terrain "$dir/training_terrain.tif" --model "$model" --pairs 100 --seed "$seed" --min-p 0.97 \
    --trial-repeats 0 -o "$out/$seed" > "$out/$seed.log" 2>&1 || { cat "$out/$seed.log" >&2; exit 1; }
done
# pairs.csv: planned (10), tiles (11), reached (15), outcome (16), failed_step (17)
cat "$out"/*/pairs.csv | awk -F, -v robot="$robot" '
  $1 == "pair" || $10 != 1 { next }
  { paths++; if ($15 == 1) transitions += $11 - 1; else { transitions += $17 + 1; failures++; by[$16]++ } }
  END {
    detail = ""; for (o in by) detail = detail " " o " " by[o];
    printf "%s: %d paths over edges >= 0.97, %d transitions, %d failures (%s), %.2f %% a transition\n",
           robot, paths, transitions, failures, (detail == "" ? " none" : substr(detail, 2)),
           (transitions > 0 ? 100 * failures / transitions : 0) }'
rm -rf "$out"
