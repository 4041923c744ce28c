#!/usr/bin/env bash
# A steady judge of a gait or controller change (issue 21): 1,800 approach trials of ROBOT (as the
# pipeline's campaigns run them: 0.3 m behind a tile's centre, entered at -45, 0 or +45 deg) on three
# held-out mixed terrains (seeds 2, 3, 4; 20 x 20 m at 0.05 m), 300 per campaign seed 5 and 6. Prints
# the successes, the outcomes, the successes by kind of ground (the trial's features: steps over
# 0.2 m, steps of 0.05-0.2 m, slopes over 0.1 rad or start tilts over 0.2 rad, the rest flat) and the
# trials that tipped while settling, before they moved. 90 s a robot on 2 cores. Chaos alone (a gait
# parameter moved by 1e-4) moves the total by about 10. Measured 2026-12-18: bspl5 1,110 (slopes
# 221 / 336, steps 0.05-0.2 m 184 / 333, 241 tipped settling; 1,036 before its roll feedforward and
# 65 % careful duty), asguard 1,254 (289 / 351, 233 / 317, 168). TRAVSIM_MODELS_DIR swaps the sidecars.
# The last line counts the trials on ground inside bspl5's envelope (ENVELOPE_STEP_M 0.12, ENVELOPE_TILT_RAD
# 0.35 = 20 deg: its envelope's step and ramp), where a robot's rate is its control, not its reach:
# 2026-12-22 bspl5 730 / 791 (0.923), asguard 715 / 752 (0.951); at 0.05 m and 0.2 rad 0.955 and 0.958.
# Usage: bench/approach_trials.sh [ROBOT] [OUT_DIR]
set -euo pipefail
robot=${1:-bspl5} out=${2:-$(mktemp -d)}
travsim=${TRAVSIM:-build/src/cli/travsim}
threads=${THREADS:-$(nproc 2>/dev/null || echo 2)}
mkdir -p "$out/$robot"
for terrain_seed in 2 3 4; do
  terrain="$out/mixed_seed$terrain_seed.tif"
  [ -f "$terrain" ] || "$travsim" terrain generate --kind mixed --size-m 20,20 --resolution-m 0.05 \
    --seed "$terrain_seed" -o "$terrain" > /dev/null
  for campaign_seed in 5 6; do
    dir="$out/$robot/mixed${terrain_seed}_seed$campaign_seed"
    "$travsim" campaign --robot "$robot" --terrain "$terrain" --trials 300 --seed "$campaign_seed" \
      --approach-m 0.3 --threads "$threads" -o "$dir" > "$dir.log" 2>&1 || { cat "$dir.log" >&2; exit 1; }
  done
done
# Columns by name: trials.csv's feature set may grow.
awk -F, -v robot="$robot" -v env_step="${ENVELOPE_STEP_M:-0.12}" -v env_tilt="${ENVELOPE_TILT_RAD:-0.35}" '
  FNR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
  {
    ok = $col["outcome"] == "success"
    step = $col["max_step_m"] + 0; slope = $col["slope_rad"] + 0; tilt = $col["start_tilt_rad"] + 0
    if (slope < 0) slope = -slope
    kind = step > 0.2 ? "steps over 0.2 m" : step > 0.05 ? "steps 0.05-0.2 m" : (slope > 0.1 || tilt > 0.2) ? "slopes" : "flat"
    n++; s += ok; outcome[$col["outcome"]]++; kn[kind]++; ks[kind] += ok
    if ($col["outcome"] == "tipped" && $col["time_s"] + 0 < 0.01) settle_tips++
    cross = $col["cross_slope_rad"] + 0; if (cross < 0) cross = -cross
    tilt_max = slope; if (tilt > tilt_max) tilt_max = tilt
    if ($col["target_tilt_rad"] + 0 > tilt_max) tilt_max = $col["target_tilt_rad"] + 0
    if (cross > tilt_max) tilt_max = cross
    if (step <= env_step && tilt_max <= env_tilt) { en++; es += ok }
  }
  END {
    printf "%s: %d of %d approach trials succeeded;", robot, s, n
    for (o in outcome) printf " %s %d", o, outcome[o]
    printf "\n  by ground:"
    split("flat,slopes,steps 0.05-0.2 m,steps over 0.2 m", order, ",")
    for (k = 1; k <= 4; k++) printf " %s %d / %d;", order[k], ks[order[k]], kn[order[k]]
    printf " tipped while settling %d\n", settle_tips
    printf "  within the envelope (steps <= %.2f m, slope, cross-slope and tilts <= %.2f rad): %d / %d (%.3f)\n",
      env_step, env_tilt, es, en, en ? es / en : 0
  }' "$out/$robot"/*/trials.csv
