#!/usr/bin/env bash
# One shard of a campaign per array task (no MPI): task K of N runs the trials with id % N == K - 1
# into DIR/shard-K. Submit the array and a merge that waits for every task:
#   jid=$(sbatch --parsable --array=1-8 --cpus-per-task=16 scripts/slurm/array.sbatch \
#         --robot asguard --terrain dem.tif --trials 100000 --approach-m 0.3 -o runs/asguard)
#   sbatch --dependency=afterok:$jid scripts/slurm/merge.sbatch runs/asguard
# The arguments are travsim campaign's (without --shard); a task that was cut off is resubmitted with
# the same command plus --resume (sbatch --array=K ...).
#SBATCH --job-name=travsim-shard
#SBATCH --output=travsim-shard-%A_%a.out
set -euo pipefail
travsim=${TRAVSIM:-travsim}
: "${SLURM_ARRAY_TASK_ID:?submit with sbatch --array=1-N}"
count=${SLURM_ARRAY_TASK_COUNT:?}
first=${SLURM_ARRAY_TASK_MIN:-1}
k=$((SLURM_ARRAY_TASK_ID - first + 1))
args=() out=""
while [ $# -gt 0 ]; do
  case "$1" in
    -o|--output) out=$2; shift 2 ;;
    *) args+=("$1"); shift ;;
  esac
done
[ -n "$out" ] || { echo "array.sbatch: give -o DIR" >&2; exit 2; }
exec "$travsim" campaign "${args[@]}" --threads "${SLURM_CPUS_PER_TASK:-1}" --shard "$k/$count" -o "$out/shard-$k"
