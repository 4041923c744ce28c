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
# Open MPI's mpirun reads the allocation from Slurm; srun --mpi=pmix works as well where Slurm's
# PMIx plugin is installed. Rank 0 only coordinates, so one task more than the workers is not wasted:
# it sleeps between messages.
exec mpirun ${TRAVSIM_MPIRUN_FLAGS:-} "$travsim" campaign --threads "$threads" "$@"
