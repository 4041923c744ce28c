#!/usr/bin/env bash
# Tries scripts/slurm/ on a one-node Slurm started here (Debian's slurm-wlm and munge:
# scripts/setup-deps.sh --with-slurm): a 240-trial campaign once through campaign.sbatch (MPI, 3
# tasks, with mpirun and with srun --mpi=pmix) and once through array.sbatch (3 shards) + merge.sbatch, each compared with the same
# campaign in one process (--overcommit: three tasks on a 2-core node). The daemons run from a scratch directory and are stopped at the end.
# Usage: bench/slurm_one_node.sh [BUILD_DIR]   (run as root: slurmd starts jobs as their user)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$(realpath "${1:-$root/build}")
export TRAVSIM=$build/src/cli/travsim
for tool in slurmctld slurmd sbatch munged mpirun; do
  command -v "$tool" >/dev/null || { echo "slurm_one_node: $tool is missing (scripts/setup-deps.sh --with-slurm)" >&2; exit 2; }
done
work=$(mktemp -d /tmp/travsim_slurm.XXXXXX)
host=$(hostname -s)
mkdir -p "$work"/{state,spool,run}
export SLURM_CONF=$work/slurm.conf
cat > "$SLURM_CONF" <<CONF
ClusterName=travsim
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=one Nodes=ALL Default=YES MaxTime=INFINITE State=UP OverSubscribe=FORCE:4
CONF
stop() {
  [ -f "$work/slurmd.pid" ] && kill "$(cat "$work/slurmd.pid")" 2>/dev/null || true
  [ -f "$work/slurmctld.pid" ] && kill "$(cat "$work/slurmctld.pid")" 2>/dev/null || true
}
trap stop EXIT
if ! pgrep -x munged >/dev/null; then
  mkdir -p /run/munge && chown munge:munge /run/munge 2>/dev/null || true
  [ -f /etc/munge/munge.key ] || { mungekey --create 2>/dev/null || create-munge-key -f; }
  munged --force
fi
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 60); do sinfo -h -o %T 2>/dev/null | grep -qE "idle|mixed" && break; sleep 0.5; done
sinfo
cd "$work/run"
"$TRAVSIM" terrain generate --kind mixed --size-m 8,8 --seed 5 -o t.tif >/dev/null
args=(--robot summit_xl --terrain t.tif --trials 240 --seed 3)
"$TRAVSIM" campaign "${args[@]}" --threads 2 -o one >/dev/null 2>&1
wait_job() {
  for _ in $(seq 600); do
    squeue -h -j "$1" 2>/dev/null | grep -q . || return 0
    sleep 0.5
  done
  echo "slurm_one_node: job $1 did not finish" >&2; return 1
}
export TRAVSIM_MPIRUN_FLAGS="--allow-run-as-root --oversubscribe"
t0=$(date +%s.%N)
jid=$(sbatch --parsable --overcommit --ntasks=3 --cpus-per-task=1 "$root/scripts/slurm/campaign.sbatch" "${args[@]}" -o mpi)
wait_job "$jid"
t1=$(date +%s.%N)
cat travsim-campaign-"$jid".out | tail -3
cmp one/trials.csv mpi/trials.csv && echo "campaign.sbatch (mpirun under the allocation, 3 tasks): trials.csv identical to one process ($(echo "$t1 - $t0" | bc) s)"
jid=$(TRAVSIM_LAUNCHER=srun sbatch --parsable --overcommit --ntasks=3 --cpus-per-task=1 "$root/scripts/slurm/campaign.sbatch" "${args[@]}" -o srun)
wait_job "$jid"
t1b=$(date +%s.%N)
cmp one/trials.csv srun/trials.csv && echo "campaign.sbatch with TRAVSIM_LAUNCHER=srun (srun --mpi=pmix, 3 tasks): trials.csv identical to one process ($(echo "$t1b - $t1" | bc) s)"
t1=$t1b
arr=$(sbatch --parsable --array=1-3 --cpus-per-task=1 "$root/scripts/slurm/array.sbatch" "${args[@]}" -o shards)
merge=$(sbatch --parsable --dependency=afterok:"$arr" "$root/scripts/slurm/merge.sbatch" shards)
wait_job "$arr"; wait_job "$merge"
t2=$(date +%s.%N)
cat travsim-merge-"$merge".out | tail -2
cmp one/trials.csv shards/merged/trials.csv && echo "array.sbatch (3 shards) + merge.sbatch: trials.csv identical to one process ($(echo "$t2 - $t1" | bc) s)"
