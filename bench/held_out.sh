#!/usr/bin/env bash
# Issue 19's closed-loop check of a pipeline's maps on terrains no training used: for every robot of
# PIPELINE_DIR, `travsim validate` on mixed terrains of the given seeds (default 3 4 6 7 8 9; the
# pipeline's own terrains are seeds 1 and 2), 100 pairs each >= 8 m apart, edges >= 0.9, paths >= the
# robot's bar as its pipeline validation used it (0.8; tradr, bspl5 and asguard_coop 0.9, asguard 0.95; BAR=P overrides). Prints
# each robot's line per terrain and pooled ("all terrains"); OUT/ROBOT/validate.md has the table,
# OUT/ROBOT.log the progress and any error (3 m 53 s for the demo's five robots, six seeds, 2 cores, a
# fast day). Usage: bench/held_out.sh PIPELINE_DIR OUT [SEED...]
set -euo pipefail
pipeline=$1 out=$2
shift 2
seeds=("$@")
[ ${#seeds[@]} -gt 0 ] || seeds=(3 4 6 7 8 9)
travsim=${TRAVSIM:-build/src/cli/travsim}
threads=${THREADS:-$(nproc 2>/dev/null || echo 2)}
mkdir -p "$out/terrains"
terrains=()
for s in "${seeds[@]}"; do
  t="$out/terrains/mixed_seed$s.tif"
  [ -f "$t" ] || "$travsim" terrain generate --kind mixed --size-m 20,20 --resolution-m 0.05 --seed "$s" -o "$t" > /dev/null
  terrains+=("$t")
done
for dir in "$pipeline"/*/; do
  robot=$(basename "$dir")
  model="$dir/model_forest_calibrated.json"
  [ -f "$model" ] || model="$dir/model_forest.json"
  [ -f "$model" ] || continue
  # The robot's path bar as its pipeline validation used it (robot_min_path_probability), else 0.8.
  bar=$(sed -n 's/^ *"min_path_probability": *\([0-9.eE+-]*\),*$/\1/p' "$dir/validation/validate.json" 2>/dev/null | head -1)
  bar=${BAR:-${bar:-0.8}}
  "$travsim" validate --model "$model" --terrain "${terrains[@]}" --pairs 100 --seed 1 --min-distance-m 8 \
    --min-p 0.9 --min-path-p "$bar" --threads "$threads" -o "$out/$robot" 2> "$out/$robot.log" | grep -v '^wrote' ||
    echo "$robot: validate failed, see $out/$robot.log"
done
