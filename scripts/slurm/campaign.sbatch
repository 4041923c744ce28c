#!/usr/bin/env bash
# One campaign across the allocation's MPI ranks: rank 0 plans and writes DIR/trials.sqlite, every
# other rank runs trials on --threads threads (src/label/campaign.h). Submit from the directory that
# holds the terrain (every node must see it and DIR: a shared filesystem):
#   sbatch --nodes=4 --ntasks-per-node=1 --cpus-per-task=16 scripts/slurm/campaign.sbatch \
#          --robot asguard --terrain dem.tif --trials 100000 --approach-m 0.3 -o runs/asguard
# The arguments are travsim campaign's; --threads defaults to the task's CPUs. Resubmitting the same
# command with --resume continues a campaign that was cut off (time limit, node failure).
#SBATCH --job-name=travsim-campaign
#SBATCH --output=travsim-campaign-%j.out
set -euo pipefail
travsim=${TRAVSIM:-travsim}
threads=${SLURM_CPUS_PER_TASK:-1}
# Open MPI's mpirun reads the allocation from Slurm; TRAVSIM_LAUNCHER=srun uses srun --mpi=pmix
# instead (Slurm's PMIx plugin: srun --mpi=list). Rank 0 only coordinates and sleeps between
# messages, so the task it takes is not wasted work.
if [ "${TRAVSIM_LAUNCHER:-mpirun}" = srun ]; then
  exec srun --mpi=pmix "$travsim" campaign --threads "$threads" "$@"
fi
exec mpirun ${TRAVSIM_MPIRUN_FLAGS:-} "$travsim" campaign --threads "$threads" "$@"
