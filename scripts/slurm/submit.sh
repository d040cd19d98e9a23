#!/usr/bin/env bash
# Runs a study as a Slurm job array of N shards, then merges them in a job that starts only
# when every shard succeeded. Prints the two job ids; the results land in OUT_DIR/merged.
#   usage: scripts/slurm/submit.sh [--fipm BINARY] STUDY.toml OUT_DIR N [sbatch options...]
# --fipm BINARY (or $FIPM) names the binary that runs the shards and the merge: `fipm`
# (default: target/release/fipm of this folder), or a program of one's own that calls
# fipm::cli::main with its controllers (examples/my_fipm.rs), so that the study's modes may
# name them. Absolute paths are safest on a cluster whose nodes mount the same file system.
set -euo pipefail
usage="usage: $0 [--fipm BINARY] STUDY.toml OUT_DIR N [sbatch options...]"
fipm=${FIPM:-$(pwd)/target/release/fipm}
case "${1:-}" in
  --fipm)
    if [ $# -lt 2 ]; then
      echo "$usage" >&2
      exit 2
    fi
    fipm=$2
    shift 2
    ;;
  --fipm=*)
    fipm=${1#--fipm=}
    shift
    ;;
esac
if [ $# -lt 3 ]; then
  echo "$usage" >&2
  exit 2
fi
study=$1
out=$2
n=$3
shift 3
case $n in '' | *[!0-9]* | 0) echo "submit: N = '$n': give a shard count >= 1" >&2; exit 2 ;; esac
# Relative to the submission folder, as the jobs start there.
case $fipm in /*) ;; */*) fipm=$(pwd)/$fipm ;; esac
if [ ! -x "$fipm" ]; then
  echo "submit: $fipm is not an executable: build it (cargo build --release [--example NAME]) or give --fipm BINARY" >&2
  exit 2
fi
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
array=$(FIPM=$fipm sbatch --parsable --export=ALL,FIPM="$fipm" --array="1-$n" \
  --output="$out/slurm-%A_%a.out" "$@" "$here/study.sbatch" "$study" "$out")
shards=$(for k in $(seq 1 "$n"); do printf '%s ' "$out/shard-$k"; done)
merge=$(sbatch --parsable --dependency="afterok:$array" --output="$out/slurm-merge-%j.out" "$@" \
  --wrap "$fipm study merge $shards--out $out/merged")
echo "$array $merge"
