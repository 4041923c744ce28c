#!/usr/bin/env bash
# Plans 15 fixed start/goal pairs on a terrain with a robot's model and replays each path in MuJoCo;
# prints how many the robot completed. Usage: bench/replay_check.sh ROBOT MODEL.json TERRAIN.tif
set -euo pipefail
robot=$1 model=$2 terrain=$3
travsim=${TRAVSIM:-build/src/cli/travsim}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$travsim" map --model "$model" --terrain "$terrain" -o "$work/maps.tif" > /dev/null
ok=0 n=0
for i in $(seq 1 15); do
  from="$(( (i * 7) % 16 + 2 )),$(( (i * 5) % 16 + 2 ))"
  to="$(( (i * 11) % 16 + 2 )),$(( (i * 3 + 8) % 16 + 2 ))"
  "$travsim" plan --maps "$work/maps.tif" --from "$from" --to "$to" -o "$work/p$i.geojson" > /dev/null 2>&1 || continue
  n=$((n + 1))
  if "$travsim" replay --robot "$robot" --terrain "$terrain" --path "$work/p$i.geojson" --json | grep -q '"reached": true'; then
    ok=$((ok + 1))
  else
    echo "  path $i ($from -> $to) not completed"
  fi
done
echo "$robot: $ok of $n planned paths completed in simulation"
