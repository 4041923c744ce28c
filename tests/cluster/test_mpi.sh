#!/usr/bin/env bash
# Campaigns and settle across MPI ranks (mpirun -n 3: rank 0 coordinates, two workers):
# - the same trials.csv and poses.csv as one process;
# - a worker killed with kill -9 mid-campaign: Open MPI ends the whole job (rank 0 too) with every
#   committed trial kept; --resume without MPI then completes exactly the planned trials, none twice;
#   the same after rank 0 itself is killed, resumed under MPI;
# - bad usage is exit 2 with a message: one rank, --shard under MPI, a directory of another campaign.
# Usage: test_mpi.sh TRAVSIM WORKDIR. Exit 77 (skip) only where mpirun is missing.
set -euo pipefail
travsim=$(realpath "$1")
work=$2
if ! command -v mpirun >/dev/null; then
  echo "SKIP: mpirun is missing (scripts/setup-deps.sh installs openmpi-bin)"
  exit 77
fi
rm -rf "$work" && mkdir -p "$work" && cd "$work"
mpi=(mpirun --allow-run-as-root --oversubscribe -n 3)
fail() { echo "FAIL: $*" >&2; exit 1; }
rows() { /usr/bin/python3 -c "import sqlite3,sys; print(sqlite3.connect('file:'+sys.argv[1]+'?mode=ro', uri=True).execute('select count(*) from trials').fetchone()[0])" "$1" 2>/dev/null || echo 0; }

"$travsim" terrain generate --kind mixed --size-m 8,8 --seed 5 -o t.tif >/dev/null
camp=(campaign --robot summit_xl --terrain t.tif --seed 3)

echo "== same numbers: mpirun -n 3 against one process"
"$travsim" "${camp[@]}" --trials 120 --threads 2 -o one >/dev/null 2>&1
"${mpi[@]}" "$travsim" "${camp[@]}" --trials 120 --threads 1 -o ranks > ranks.log 2>&1 || { cat ranks.log; fail "mpirun campaign"; }
cmp one/trials.csv ranks/trials.csv || fail "trials.csv differs between mpirun -n 3 and one process"
grep -q "MPI worker ranks" ranks.log || fail "the progress lines do not name the worker ranks"
echo "identical trials.csv (120 trials)"

echo "== settle: the same poses"
"$travsim" settle --robot summit_xl --terrain t.tif --stride-m 0.8 --headings 4 --threads 2 -o one_poses.tif >/dev/null 2>&1
"${mpi[@]}" "$travsim" settle --robot summit_xl --terrain t.tif --stride-m 0.8 --headings 4 --threads 1 -o ranks_poses.tif > settle.log 2>&1 ||
  { cat settle.log; fail "mpirun settle"; }
grep -q "MPI worker ranks" settle.log || fail "settle's progress lines do not name the worker ranks"
cmp one_poses.csv ranks_poses.csv || fail "poses.csv differs between mpirun -n 3 and one process"
echo "identical poses.csv"

echo "== the pipeline: its campaigns across the ranks, the same summary"
cat > small.json <<'JSON'
{ "robots": ["summit_xl"], "trials": 60, "repeats": 2,
  "training_terrain": {"generator": {"kind": "mixed", "size_m": [7, 7], "seed": 3}},
  "target_terrain": {"generator": {"kind": "mixed", "size_m": [7, 7], "seed": 4}},
  "start_m": [2.3, 2.3], "goal_m": [5.0, 5.0], "min_probability": 0.3, "calibration_pairs": 4,
  "calibration_rounds": 1, "validation_pairs": 3, "validation_min_distance_m": 3,
  "render_width": 96, "render_height": 72, "dataset_frames": 4 }
JSON
"$travsim" pipeline --config small.json --threads 2 -o pipe_one >/dev/null 2>&1
"${mpi[@]}" "$travsim" pipeline --config small.json --threads 1 -o pipe_ranks > pipe.log 2>&1 || { cat pipe.log; fail "mpirun pipeline"; }
cmp pipe_one/summit_xl/campaign/trials.csv pipe_ranks/summit_xl/campaign/trials.csv || fail "the pipeline's campaign differs under MPI"
/usr/bin/python3 - pipe_one/summary.json pipe_ranks/summary.json <<'PY' || fail "the pipeline's summary.json differs under MPI"
import json, sys
def strip(x):  # wall times and rates differ between runs; threads is not part of a result
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items() if k != "threads" and not any(t in k for t in ("wall", "time_s", "per_s", "_ms"))}
    return [strip(v) for v in x] if isinstance(x, list) else x
a, b = (strip(json.load(open(f))) for f in sys.argv[1:])
sys.exit(0 if a == b else 1)
PY
echo "pipeline: same campaign and summary.json"

# Starts a 200-trial campaign under MPI, kills rank $1 with kill -9 once some trials are committed,
# and checks the job ended with fewer trials than planned.
kill_rank() {
  local rank=$1 dir=$2
  "${mpi[@]}" "$travsim" "${camp[@]}" --trials 200 --threads 1 -o "$dir" > "$dir.log" 2>&1 &
  local job=$!
  for _ in $(seq 600); do
    [ "$(rows "$dir/trials.sqlite")" -ge 20 ] && break
    sleep 0.1
  done
  local victim=""
  for pid in $(pgrep -f "travsim campaign .* -o $dir" || true); do
    if tr '\0' '\n' < "/proc/$pid/environ" 2>/dev/null | grep -qx "OMPI_COMM_WORLD_RANK=$rank"; then victim=$pid; fi
  done
  [ -n "$victim" ] || fail "no rank $rank process found"
  kill -9 "$victim"
  if wait "$job"; then fail "mpirun succeeded although rank $rank was killed"; fi
  local kept; kept=$(rows "$dir/trials.sqlite")
  echo "rank $rank killed: the job stopped with $kept of 200 trials committed"
  [ "$kept" -ge 20 ] && [ "$kept" -lt 200 ] || fail "expected 20..199 committed trials, found $kept"
}
"$travsim" "${camp[@]}" --trials 200 --threads 2 -o whole >/dev/null 2>&1

echo "== a worker killed mid-campaign, resumed without MPI"
kill_rank 1 killed_worker
"$travsim" "${camp[@]}" --trials 200 --threads 2 --resume -o killed_worker > resume.log 2>&1 || { cat resume.log; fail "resume"; }
cmp whole/trials.csv killed_worker/trials.csv || fail "the resumed campaign differs from the one-go campaign"
[ "$(rows killed_worker/trials.sqlite)" -eq 200 ] || fail "the resumed store does not hold exactly 200 trials"
echo "resumed: exactly the 200 planned trials, identical to a one-go run"

echo "== rank 0 killed mid-campaign, resumed under MPI"
kill_rank 0 killed_coordinator
"${mpi[@]}" "$travsim" "${camp[@]}" --trials 200 --threads 1 --resume -o killed_coordinator > resume0.log 2>&1 || { cat resume0.log; fail "MPI resume"; }
cmp whole/trials.csv killed_coordinator/trials.csv || fail "the MPI-resumed campaign differs from the one-go campaign"
echo "resumed under MPI: identical to a one-go run"

echo "== bad usage: exit 2 with a message"
expect2() {
  local want=$1; shift
  set +e; "$@" > bad.log 2>&1; local rc=$?; set -e
  [ "$rc" -eq 2 ] || { cat bad.log; fail "exit $rc, not 2: $*"; }
  grep -q "$want" bad.log || { cat bad.log; fail "no '$want' in the message"; }
}
expect2 "leaves no worker" mpirun --allow-run-as-root -n 1 "$travsim" "${camp[@]}" --trials 10 -o one_rank
expect2 "under MPI" "${mpi[@]}" "$travsim" "${camp[@]}" --trials 10 --shard 1/2 -o sharded
expect2 "holds a different campaign" "${mpi[@]}" "$travsim" campaign --robot asguard --terrain t.tif --seed 3 --trials 120 --resume -o ranks
expect2 "leaves no worker" mpirun --allow-run-as-root -n 1 "$travsim" settle --robot summit_xl --terrain t.tif --stride-m 2 -o p1.tif
echo "PASS"
