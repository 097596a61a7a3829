#!/usr/bin/env bash
# studies/controller-gains.toml as a Slurm job array of 8 shards (docs/studies.md, "Sharding and
# merge"). Each task runs one shard into its own directory, results/controller-gains/shard-ID:
# rubsim reads the shard from the array itself, SLURM_ARRAY_TASK_ID − SLURM_ARRAY_TASK_MIN of
# SLURM_ARRAY_TASK_COUNT, so the command needs no --shard. The array must be contiguous. 336
# points, 42 per task.
#
# Submit from the repository root (the study's paths are relative to it), with `rubsim` on PATH
# or built in ./target/release (`cargo build --release`). Then queue the merge behind the array:
#
#   JOBID=$(sbatch --parsable docs/cluster/slurm-study.sh)
#   sbatch --dependency=afterok:$JOBID --wrap "rubsim study merge results/controller-gains/shard-* --out results/controller-gains/merged"
#
# (write ./target/release/rubsim in the --wrap if rubsim is not on PATH). When both are done:
#
#   rubsim study results/controller-gains/merged --best
#
# A task that was cut off (time limit, lost node) resumes its shard when it is run again, keeping
# the points it finished. Resubmit the whole array: finished shards return at once. Or run the
# one shard with an explicit --shard, e.g. task 3:
#
#   sbatch --cpus-per-task=4 --wrap "rubsim study studies/controller-gains.toml --out results/controller-gains/shard-3 --shard 3/8 --jobs 4 --quiet"
#
# Do not resubmit it as `--array=3`: that array has one task, so it would be the whole study,
# and rubsim refuses to put it into shard-3's directory. Exit code 0 means that every point of
# the shard is recorded; a point that failed is in the table with its error (status `failed`).
# Drop --quiet to get a progress line every 10 s in the task's log.

#SBATCH --job-name=rubsim-controller-gains
#SBATCH --array=0-7
#SBATCH --cpus-per-task=4
#SBATCH --mem=2G
#SBATCH --time=00:30:00
#SBATCH --output=slurm-controller-gains-%A_%a.out

set -euo pipefail

if command -v rubsim >/dev/null 2>&1; then
    rubsim=rubsim
else
    rubsim=./target/release/rubsim
fi

"$rubsim" study studies/controller-gains.toml \
    --out "results/controller-gains/shard-$SLURM_ARRAY_TASK_ID" \
    --jobs "$SLURM_CPUS_PER_TASK" \
    --quiet
