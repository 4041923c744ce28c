#!/usr/bin/env bash
# Installs what is missing, builds travsim, analyses the built-in regression course (DEMO_ENVELOPES=1:
# also measures every robot's envelope) and runs the main job (travsim pipeline, default config). Outputs go to out/demo/
# (override with the first argument); out/demo/pipeline/report.html is the thing to read.
set -euo pipefail
cd "$(dirname "$0")/.."

./scripts/setup-deps.sh
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j "$jobs" --target travsim
travsim=build/src/cli/travsim
out=${1:-out/demo}
mkdir -p "$out"

echo "== terrain: the regression course (seed 0)"
"$travsim" terrain generate --kind course --resolution-m 0.05 --seed 0 --preview "$out/terrain.png" -o "$out/terrain.tif"
"$travsim" terrain info "$out/terrain.tif"
"$travsim" terrain info --json "$out/terrain.tif" > "$out/terrain_info.json"
echo "== features of every 0.65 m tile x 8 directions"
"$travsim" terrain features "$out/terrain.tif" --tile-m 0.65 -o "$out/features.csv"
echo "== geometric labels (slope < 0.5 rad traversable, > 0.8 rad not)"
"$travsim" terrain labels "$out/terrain.tif" -o "$out/labels.tif"
echo "== robots"
"$travsim" robots
if [ "${DEMO_ENVELOPES:-0}" = 1 ]; then
  # Opt-in (35 s on 2 cores): models/README.md has the table and the regression tests pin it.
  echo "== capability envelopes on fixed terrains (ramps, steps, ditches, flat)"
  # One probe sweep per core at a time (each envelope is single-threaded).
  printf '%s\n' summit_xl asguard asguard_coop tradr bspl5 trx4 |
    xargs -P "$jobs" -I{} sh -c '"$0" envelope --robot "$1" -o "$2/envelope_$1.json" 2>/dev/null' "$travsim" {} "$out"
fi

echo "== the main job: travsim pipeline (default config: every robot, 1500 trials each, asguard_coop 500; resumes if interrupted)"
"$travsim" pipeline --threads "$jobs" -o "$out/pipeline"
echo "== done: $(ls "$out" | tr '\n' ' ')"
