#!/usr/bin/env bash
# Joins the shards array.sbatch wrote under DIR into DIR/merged (trials.sqlite, trials.csv):
#   sbatch --dependency=afterok:$jid scripts/slurm/merge.sbatch DIR
#SBATCH --job-name=travsim-merge
#SBATCH --output=travsim-merge-%j.out
set -euo pipefail
travsim=${TRAVSIM:-travsim}
dir=${1:?usage: merge.sbatch DIR}
exec "$travsim" merge "$dir"/shard-* -o "$dir/merged"
