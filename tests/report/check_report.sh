#!/usr/bin/env bash
# report.html in a real browser (headless Chromium at a laptop's 1366 x 768): every image loads,
# no table is wider than the window, one verdict line per robot opens the page; a screenshot is kept.
# A deliberately broken copy (a missing image, an over-wide table) must be caught, so the check can fail.
# Usage: check_report.sh TRAVSIM_EXE SCRATCH_DIR
set -euo pipefail
exe=$(realpath "$1") scratch=$2 here=$(cd "$(dirname "$0")" && pwd)
command -v chromium >/dev/null || { echo "FAIL: chromium not installed (scripts/setup-deps.sh installs it)" >&2; exit 1; }
rm -rf "$scratch" && mkdir -p "$scratch" && cd "$scratch"
fail() { echo "FAIL: $*" >&2; exit 1; }

cat > config.json <<'JSON'
{ "robots": ["summit_xl", "asguard"], "trials": 40, "repeats": 2,
  "training_terrain": {"generator": {"kind": "mixed", "size_m": [7, 7], "seed": 3}},
  "target_terrain": {"generator": {"kind": "mixed", "size_m": [7, 7], "seed": 4}},
  "start_m": [2.3, 2.3], "goal_m": [5.0, 5.0], "min_probability": 0.3,
  "calibration_pairs": 4, "calibration_rounds": 1, "validation_pairs": 3, "validation_min_distance_m": 3,
  "render_width": 320, "render_height": 240, "dataset_frames": 12 }
JSON
"$exe" pipeline --config config.json --threads 2 -o run >/dev/null 2>pipeline.log || { cat pipeline.log; fail "pipeline"; }

browser() { chromium --headless --no-sandbox --disable-gpu --hide-scrollbars --window-size=1366,768 "$@" 2>/dev/null; }

# Prints the checker's JSON for PAGE (a copy of it, in the report's folder so relative images resolve).
check() {
  cp "$here/check_report.js" run/travsim_check.js
  sed 's#</body>#<script src="travsim_check.js"></script></body>#' "$1" > run/travsim_check.html
  browser --virtual-time-budget=10000 --dump-dom "file://$scratch/run/travsim_check.html" |
    sed -n 's#.*<pre id="travsim-check">\(.*\)</pre>.*#\1#p'
}

result=$(check run/report.html)
echo "report.html: $result"
[[ -n "$result" ]] || fail "the checker did not run"
[[ "$result" == *'"broken":[]'* ]] || fail "images failed to load: $result"
[[ "$result" == *'"overflowing":[]'* ]] || fail "tables wider than the window: $result"
[[ "$result" == *'"page_overflows":false'* ]] || fail "the page scrolls sideways: $result"
[[ "$result" =~ \"images\":([0-9]+) ]] && (( BASH_REMATCH[1] >= 7 )) || fail "expected >= 7 images: $result"
[[ "$result" == *'"verdicts":["summit_xl: '*'","asguard: '*'"]'* ]] || fail "no verdict line per robot at the top: $result"

browser --screenshot="$scratch/report.png" "file://$scratch/run/report.html" >/dev/null
[[ $(stat -c %s report.png) -gt 20000 ]] || fail "screenshot missing or blank"
echo "screenshot: $scratch/report.png"

# The check itself must be able to fail.
sed 's#</body>#<p><img src="missing.png"></p><table><tr><td style="white-space:nowrap">'"$(printf 'wide%.0s' {1..400})"'</td></tr></table></body>#' \
  run/report.html > run/broken.html
bad=$(check run/broken.html)
[[ "$bad" == *'"broken":["missing.png"]'* && "$bad" != *'"overflowing":[]'* ]] || fail "the checker missed a broken page: $bad"
echo "ok"
