#!/usr/bin/env bash
# `fipm study run FILE --out DIR` that first says what DIR holds (`fipm study status`: new,
# resumes, complete, or made by another build or another study file) and starts over a study
# that another build of fipm or another version of its file made: `fipm study run --restart`,
# which removes only the files a study wrote there (docs/studies.md). A folder holding files
# that are not a study's stops it, untouched. Used by scripts/reproduce.sh --studies and the
# fit scripts.
#   usage: scripts/study_run.sh FIPM_BINARY STUDY.toml OUT_DIR [study run options...]
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: $0 FIPM_BINARY STUDY.toml OUT_DIR [study run options...]" >&2
  exit 2
fi
fipm=$1
file=$2
dir=$3
shift 3
line=$("$fipm" study status "$file" --out "$dir")
echo "study: $dir: $line" >&2
case ${line%%:*} in
  new | resumes | complete) exec "$fipm" study run "$file" --out "$dir" "$@" ;;
  other-build | other-study) exec "$fipm" study run "$file" --out "$dir" --restart "$@" ;;
  *)
    echo "study: $dir: move those files away, or give another folder" >&2
    exit 1
    ;;
esac
