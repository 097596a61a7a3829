#!/usr/bin/env bash
# A study as a Slurm job array of 8 shards (docs/studies.md, "Sharding and merge"):
#
#   sbatch docs/cluster/slurm-study.sh STUDY [RESULTS]
#
# STUDY is the study file (its scenario paths are relative to it, so any working directory
# does); RESULTS is where the shards go, results/NAME by default (NAME: the study file's name
# without .toml), relative to the directory sbatch was run from. Each task runs one shard into
# RESULTS/shard-ID: rubsim reads the shard from the array itself, SLURM_ARRAY_TASK_ID −
# SLURM_ARRAY_TASK_MIN of SLURM_ARRAY_TASK_COUNT, so the command needs no --shard. The array
# must be contiguous. `rubsim` is taken from PATH, else from target/release under the directory
# sbatch was run from (`cargo build --release`). Then queue the merge behind the array:
#
#   JOBID=$(sbatch --parsable docs/cluster/slurm-study.sh studies/controller-gains.toml)
#   sbatch --dependency=afterok:$JOBID --wrap "rubsim study merge results/controller-gains/shard-* --out results/controller-gains/merged"
#
# (write ./target/release/rubsim in the --wrap if rubsim is not on PATH). When both are done:
#
#   rubsim study results/controller-gains/merged --best
#
# Adapt the #SBATCH lines below to your cluster, on the sbatch command line (`sbatch
# --cpus-per-task=8 --array=0-15 …` overrides them) or in a copy. A request no node or
# partition can meet is not refused: the array pends for ever with Reason=PartitionConfig
# (`squeue -j JOBID -o %R`). So:
#   --cpus-per-task  at most the CPUs of one node (`sinfo -o "%P %c"`); it is also the shard's
#                    number of parallel runs (--jobs)
#   --mem            at most a node's memory (`sinfo -o "%P %m"`, MB); a run takes about 11 MiB
#                    (BENCHMARKS.md), so 1G is ample for a few parallel runs
#   --time           at most the partition's limit (`sinfo -o "%P %l"`); a shard's time is its
#                    points × a run's wall time ÷ --cpus-per-task
#   --array          0-(N−1) for N shards, contiguous; more shards than points leaves some empty
#
# A task that was cut off (time limit, lost node) resumes its shard when it is run again, keeping
# the points it finished. Resubmit the whole array: finished shards return at once. Or run the
# one shard with an explicit --shard, e.g. task 3:
#
#   sbatch --cpus-per-task=2 --wrap "rubsim study studies/controller-gains.toml --out results/controller-gains/shard-3 --shard 3/8 --jobs 2 --quiet"
#
# Do not resubmit it as `--array=3`: that array has one task, so it would be the whole study,
# and rubsim refuses to put it into shard-3's directory. Exit code 0 means that every point of
# the shard is recorded; a point that failed is in the table with its error (status `failed`).
# Drop --quiet to get a progress line every 10 s in the task's log. tests/slurm/run submits this
# file unchanged to a one-node Slurm and compares the merge with a local run byte for byte.

#SBATCH --job-name=rubsim-study
#SBATCH --array=0-7
#SBATCH --cpus-per-task=2
#SBATCH --mem=1G
#SBATCH --time=00:30:00
#SBATCH --output=slurm-rubsim-study-%A_%a.out

set -euo pipefail

study="${1:?usage: sbatch docs/cluster/slurm-study.sh STUDY [RESULTS]}"
results="${2:-results/$(basename "$study" .toml)}"

if command -v rubsim >/dev/null 2>&1; then
    rubsim=rubsim
else
    rubsim="${SLURM_SUBMIT_DIR:-.}/target/release/rubsim"
fi

"$rubsim" study "$study" \
    --out "$results/shard-$SLURM_ARRAY_TASK_ID" \
    --jobs "${SLURM_CPUS_PER_TASK:-1}" \
    --quiet
