#!/usr/bin/env bash
# Runs a study as a Slurm job array of N shards, then merges them in a job that starts only
# when every shard succeeded. Prints the two job ids; the results land in OUT_DIR/merged.
#   usage: scripts/slurm/submit.sh STUDY.toml OUT_DIR N [sbatch options...]
# $FIPM names the binary (default: target/release/fipm, absolute paths are safest on a
# cluster whose nodes mount the same file system).
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: $0 STUDY.toml OUT_DIR N [sbatch options...]" >&2
  exit 2
fi
study=$1
out=$2
n=$3
shift 3
case $n in '' | *[!0-9]* | 0) echo "submit: N = '$n': give a shard count >= 1" >&2; exit 2 ;; esac
fipm=${FIPM:-$(pwd)/target/release/fipm}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
array=$(FIPM=$fipm sbatch --parsable --export=ALL,FIPM="$fipm" --array="1-$n" \
  --output="$out/slurm-%A_%a.out" "$@" "$here/study.sbatch" "$study" "$out")
shards=$(for k in $(seq 1 "$n"); do printf '%s ' "$out/shard-$k"; done)
merge=$(sbatch --parsable --dependency="afterok:$array" --output="$out/slurm-merge-%j.out" "$@" \
  --wrap "$fipm study merge $shards--out $out/merged")
echo "$array $merge"
