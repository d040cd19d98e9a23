#!/usr/bin/env bash
# One shard of a study per array task; submit with scripts/slurm/submit.sh, which also queues
# the merge. By hand: sbatch --array=1-N scripts/slurm/study.sbatch STUDY.toml OUT_DIR
# $FIPM names the binary (default: target/release/fipm of the submission folder): fipm, or a
# program of one's own that calls fipm::cli::main with its controllers (submit.sh --fipm).
#SBATCH --job-name=fipm-study
#SBATCH --cpus-per-task=2
set -euo pipefail
study=$1
out=$2
fipm=${FIPM:-target/release/fipm}
k=$SLURM_ARRAY_TASK_ID
n=$SLURM_ARRAY_TASK_COUNT
# Shards are indexed 1..N like the array; a re-queued task resumes its shard's folder.
exec "$fipm" study run "$study" --out "$out/shard-$k" --shard "$k/$n" --threads "${SLURM_CPUS_PER_TASK:-1}"
