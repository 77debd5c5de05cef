#!/usr/bin/env bash
# A sweep fanned out as a Slurm job array: task k runs shard k of N of the same sweep file.
#   sbatch --array=1-8 docs/cluster/robofly-sweep-array.slurm config/sweeps/seed.toml /scratch/$USER/seed
# then, once every task has finished (or with --dependency=afterok:<array job id>):
#   robofly merge --out /scratch/$USER/seed/merged /scratch/$USER/seed/shard-*-of-8
# Run from a checkout with `cargo build --release -p robofly` done; `robofly sweep` over ROS 2
# moves itself into a private network namespace with only the loopback (needs unshare, i.e.
# root or user namespaces on the nodes); otherwise set transport = "iceoryx2" in the sweep file.
#SBATCH --job-name=robofly-sweep
#SBATCH --cpus-per-task=2
#SBATCH --mem=1G
#SBATCH --time=00:30:00
#SBATCH --requeue
set -euo pipefail
sweep=${1:?sweep file}
runs=${2:?folder for the shard folders}
n=${SLURM_ARRAY_TASK_COUNT:?submit as an array job: sbatch --array=1-N}
i=${SLURM_ARRAY_TASK_ID}
dir="$runs/shard-$i-of-$n"
robofly=${ROBOFLY:-target/release/robofly}
if [ -f "$dir/sweep.toml" ]; then
  # A requeued task continues its shard instead of starting it again.
  exec "$robofly" sweep --resume "$dir" -q
fi
exec "$robofly" sweep "$sweep" --shard "$i/$n" --out "$dir" -q
