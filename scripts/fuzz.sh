#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan) in build-fuzz/ and runs each for SECONDS (default
# 30) on a seed corpus made from the repository's own data. Findings (crash-*, leak-*, timeout-*) land in
# build-fuzz/findings/TARGET/; the summary line per target gives executions and findings.
#   ./scripts/fuzz.sh            # 30 s each: a smoke run
#   ./scripts/fuzz.sh 600        # 10 minutes each, as recorded in the README
#   ./scripts/fuzz.sh 60 fuzz_maps fuzz_model   # some targets only
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-30}
shift || true
targets=("$@")
[[ ${#targets[@]} -gt 0 ]] || targets=(fuzz_raster fuzz_robot fuzz_model fuzz_maps fuzz_pipeline_config fuzz_service)

./scripts/setup-deps.sh
if ! command -v clang++ >/dev/null || ! dpkg-query -W -f='${Status}' libclang-rt-14-dev 2>/dev/null | grep -q "ok installed"; then
  SUDO=""; [[ $(id -u) -ne 0 ]] && SUDO=sudo
  $SUDO apt-get install -y -qq --no-install-recommends clang libclang-rt-14-dev
fi

B=build-fuzz
CXX=clang++ CC=clang cmake -S . -B $B -DTRAVSIM_FUZZ=ON -DTRAVSIM_BUILD_TESTS=OFF -DTRAVSIM_BUILD_BENCH=OFF \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build $B -j"$(nproc)" --target "${targets[@]}" travsim >/dev/null

# Seed corpora from the repository: real rasters, the built-in robots, a small model and its maps,
# the default pipeline config, a few service requests.
seeds=$B/seeds
if [[ ! -f $seeds/done ]]; then
  rm -rf $seeds && mkdir -p $seeds/{raster,robot,model,maps,config,service}
  T=$B/src/cli/travsim
  cp tests/data/real/*.tif $seeds/raster/
  $T terrain generate --kind mixed --size-m 6,6 --seed 1 -o $seeds/raster/mixed.tif >/dev/null
  printf 'ncols 4\nnrows 4\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value -9999\n1 2 3 4\n1 2 3 4\n1 2 -9999 4\n1 2 3 4\n' >$seeds/raster/grid.asc
  for r in models/*/; do
    name=$(basename "$r")
    mjcf=$(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['mjcf'])" "$r/robot.json")
    /usr/bin/python3 - "$r/robot.json" "$r/$mjcf" "$seeds/robot/$name" <<'PY'
import json, sys
spec = json.load(open(sys.argv[1])); spec["mjcf"] = "model.xml"
open(sys.argv[3], "w").write(json.dumps(spec, indent=1) + "\n--MJCF--\n" + open(sys.argv[2]).read())
PY
  done
  w=$B/seedwork && rm -rf $w && mkdir -p $w
  $T campaign --robot summit_xl --terrain $seeds/raster/mixed.tif --trials 40 --threads 2 -o $w/c >/dev/null
  $T train --data $w/c --repeats 1 -o $seeds/model/mlp.json >/dev/null
  $T train --data $w/c --repeats 1 --model tree -o $seeds/model/tree.json >/dev/null
  $T map --model $seeds/model/mlp.json --terrain $seeds/raster/mixed.tif -o $seeds/maps/maps.tif >/dev/null
  $T pipeline --print-default-config >$seeds/config/default.json
  printf 'GET /v1/health\napplication/json\n' >$seeds/service/health
  printf 'POST /v1/terrains\napplication/json\n{"kind": "rough", "size_m": [3, 3], "resolution_m": 0.1, "seed": 2}' >$seeds/service/terrain
  printf 'POST /v1/jobs\napplication/json\n{"kind": "campaign", "robot": "summit_xl", "terrain": "x", "parameters": {"trials": 2}}' >$seeds/service/job
  printf 'GET /v1/jobs/job-1/result/trials.csv\napplication/json\n' >$seeds/service/result
  { printf 'POST /v1/terrains?resolution_m=0.1&height_scale_m=0.001\nimage/tiff\n'; cat $seeds/raster/mixed.tif; } >$seeds/service/upload
  touch $seeds/done
fi

declare -A corpus=([fuzz_raster]=raster [fuzz_robot]=robot [fuzz_model]=model [fuzz_maps]=maps
                   [fuzz_pipeline_config]=config [fuzz_service]=service)
status=0
for t in "${targets[@]}"; do
  work=$B/corpus/$t findings=$B/findings/$t
  mkdir -p "$work" "$findings"
  log=$B/findings/$t.log
  # GDAL and MuJoCo keep process-wide caches that LeakSanitizer reports at exit: leaks are not findings.
  ASAN_OPTIONS=detect_leaks=0 timeout $((seconds + 120)) $B/fuzz/$t "$work" "$B/seeds/${corpus[$t]}" \
    -max_total_time="$seconds" -timeout=30 -rss_limit_mb=4096 -max_len=262144 \
    -artifact_prefix="$findings/" -print_final_stats=1 >"$log" 2>&1 || true
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  found=$(find "$findings" -type f | wc -l)
  echo "fuzz: $t: ${seconds} s, ${execs} executions, ${found} finding(s) (log $log)"
  [[ $found -eq 0 ]] || status=1
done
exit $status
