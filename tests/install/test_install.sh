#!/usr/bin/env bash
# The installed travsim, as a user gets it: `cmake --install` into a prefix and the .deb that CPack
# makes, unpacked with dpkg-deb -x (never installed on the test machine). Each must find its own
# robots without TRAVSIM_MODELS_DIR and run from any directory.
# Usage: test_install.sh BUILD_DIR SCRATCH_DIR
set -euo pipefail
build=$(cd "$1" && pwd) scratch=$2
rm -rf "$scratch"
mkdir -p "$scratch/elsewhere"
scratch=$(cd "$scratch" && pwd)
unset TRAVSIM_MODELS_DIR

fail() { echo "FAIL: $*" >&2; exit 1; }

# Runs PREFIX/bin/travsim from a directory unrelated to the build and checks what it finds.
check_prefix() {
  local prefix=$1 exe=$1/bin/travsim
  [[ -x "$exe" ]] || fail "$exe missing"
  cd "$scratch/elsewhere"
  [[ $("$exe" --version) == "travsim "* ]] || fail "$exe --version"
  local dirs
  dirs=$("$exe" robots --json | sed -n 's/.*"model_dir": "\(.*\)".*/\1/p')
  [[ $(wc -l <<<"$dirs") -ge 6 ]] || fail "robots --json listed fewer than 6 robots: $dirs"
  while read -r d; do
    [[ "$d" == "$prefix/share/travsim/models/"* ]] || fail "robot model $d is not under $prefix"
  done <<<"$dirs"
  [[ -s "$prefix/share/man/man1/travsim.1" ]] || fail "no man page"
  grep -q '^\.SS "travsim campaign"' "$prefix/share/man/man1/travsim.1" || fail "man page lacks travsim campaign"
  [[ -s "$prefix/share/doc/travsim/openapi.yaml" ]] || fail "no openapi.yaml"
  "$exe" terrain generate --kind rough --size-m 4,4 --seed 1 -o terrain.tif >/dev/null
  "$exe" campaign --robot summit_xl --terrain terrain.tif --trials 12 --threads 2 --seed 5 -o campaign >/dev/null
  [[ $(wc -l < campaign/trials.csv) -eq 13 ]] || fail "campaign wrote $(wc -l < campaign/trials.csv) lines"
  echo "ok: $exe ($(wc -l <<<"$dirs") robots from $prefix/share/travsim/models, a 12-trial campaign)"
}

# 1. cmake --install, and the installed pipeline on a small config from another directory.
cmake --install "$build" --prefix "$scratch/prefix" >/dev/null
check_prefix "$scratch/prefix"
cat > "$scratch/elsewhere/pipeline.json" <<'JSON'
{ "robots": ["summit_xl"], "trials": 30, "repeats": 2,
  "training_terrain": {"generator": {"kind": "mixed", "size_m": [6, 6], "seed": 3}},
  "target_terrain": {"generator": {"kind": "mixed", "size_m": [6, 6], "seed": 4}},
  "start_m": [2.0, 2.0], "goal_m": [4.5, 4.5], "min_probability": 0.3,
  "calibration_pairs": 4, "calibration_rounds": 1, "validation_pairs": 2, "validation_min_distance_m": 2,
  "render_width": 96, "render_height": 72, "dataset_frames": 12 }
JSON
(cd "$scratch/elsewhere" && "$scratch/prefix/bin/travsim" pipeline --config pipeline.json --threads 2 -o run >/dev/null)
for f in report.md report.html summary.json summit_xl/maps.tif summit_xl/scene.png; do
  [[ -s "$scratch/elsewhere/run/$f" ]] || fail "installed pipeline wrote no $f"
done
echo "ok: installed pipeline ran from $scratch/elsewhere"

# 2. The .deb: declared dependencies, then unpacked and run.
rm -rf "$scratch/elsewhere"/*
(cd "$build" && cpack -G DEB -B "$scratch/pkg" >/dev/null)
deb=$(ls "$scratch"/pkg/travsim_*_*.deb)
depends=$(dpkg-deb -f "$deb" Depends)
for lib in libmujoco2.2.2 libgdal libompl libopencv-ml libosmesa6 libsqlite3; do
  grep -q "$lib" <<<"$depends" || fail "the .deb does not depend on $lib: $depends"
done
# (grep -q on a pipe would end dpkg-deb with SIGPIPE under pipefail: lists go through variables)
contents=$(dpkg-deb -c "$deb")
grep -q './usr/share/travsim/models/tradr/robot.json' <<<"$contents" || fail "the .deb lacks the robots"
dpkg-deb -x "$deb" "$scratch/deb"
check_prefix "$scratch/deb/usr"
echo "ok: $(basename "$deb"), Depends: $depends"
