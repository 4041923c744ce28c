#!/usr/bin/env bash
# Installs what is missing, builds travsim and runs the main job on the built-in default terrain
# (the regression course). Outputs go to out/demo/ (override with the first argument).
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
"$travsim" terrain generate --kind course --resolution-m 0.05 --seed 0 -o "$out/terrain.tif"
"$travsim" terrain info "$out/terrain.tif"
"$travsim" terrain info --json "$out/terrain.tif" > "$out/terrain_info.json"
echo "== features of every 0.65 m tile x 8 directions"
"$travsim" terrain features "$out/terrain.tif" --tile-m 0.65 -o "$out/features.csv"
echo "== geometric labels (slope < 0.5 rad traversable, > 0.8 rad not)"
"$travsim" terrain labels "$out/terrain.tif" -o "$out/labels.tif"
echo "== robots"
"$travsim" robots
echo "== capability envelopes on fixed terrains (ramps, steps, ditches, flat)"
for robot in summit_xl asguard asguard_coop; do
  "$travsim" envelope --robot "$robot" -o "$out/envelope_$robot.json" 2>/dev/null
done
echo "== campaign: 2000 summit_xl trials on a seeded 20 x 20 m mixed terrain (resumes if interrupted)"
"$travsim" terrain generate --kind mixed --size-m 20,20 --resolution-m 0.05 --seed 1 -o "$out/mixed_terrain.tif"
"$travsim" campaign --robot summit_xl --terrain "$out/mixed_terrain.tif" --trials 2000 --seed 1 \
  --threads "$jobs" --resume -o "$out/campaign_summit_xl"
echo "== models: MLP and decision tree, metrics over 100 random splits"
"$travsim" train --data "$out/campaign_summit_xl" --model mlp --hidden 10 --repeats 100 --seed 1 -o "$out/model_summit_xl_mlp.json"
"$travsim" train --data "$out/campaign_summit_xl" --model tree --max-depth 5 --repeats 100 --seed 1 -o "$out/model_summit_xl_tree.json"
echo "== maps of a different terrain (mixed, seed 2)"
"$travsim" terrain generate --kind mixed --size-m 20,20 --resolution-m 0.05 --seed 2 -o "$out/target_terrain.tif"
"$travsim" map --model "$out/model_summit_xl_mlp.json" --terrain "$out/target_terrain.tif" \
  -o "$out/maps_summit_xl.tif" --png "$out/maps_summit_xl.png"
echo "== a path across the target terrain, planned on the map and replayed in MuJoCo"
"$travsim" plan --maps "$out/maps_summit_xl.tif" --from 2,2 --to 10,18 --min-p 0.6 -o "$out/path_summit_xl.geojson"
"$travsim" replay --robot summit_xl --terrain "$out/target_terrain.tif" --path "$out/path_summit_xl.geojson" \
  | tee "$out/replay_summit_xl.txt"
echo "== renders (off-screen, no display needed)"
for robot in summit_xl asguard asguard_coop; do
  "$travsim" render scene --robot "$robot" --terrain "$out/target_terrain.tif" --tile 15,15 --dir NE \
    --width 640 --height 480 -o "$out/renders/scene_$robot.png"
done
"$travsim" render paths --terrain "$out/target_terrain.tif" "$out/path_summit_xl.geojson" --labels summit_xl \
  -o "$out/renders/paths.png"
echo "== done: $(ls "$out" | tr '\n' ' ')"
