# Sourced by the shell scripts that write files (the shell side of scripts/outfile.py).
#   to FILE COMMAND [ARGS...]
# COMMAND's stdout into FILE, written whole and only when the command succeeds: into a new
# hidden file beside it that mktemp creates (never through a link someone left at a fixed
# name), then renamed over FILE with `mv -T`, so a link at FILE is replaced, not followed,
# even one to a folder (plain mv would move the file into it). A command that fails leaves
# FILE as it was and removes only its own temporary file. The file is as readable as the
# umask lets any new file be (mktemp's are the owner's alone).
to() {
  local file=$1 tmp
  shift
  tmp=$(mktemp "$(dirname -- "$file")/.$(basename -- "$file").XXXXXX")
  if "$@" > "$tmp" && chmod "$(printf '%o' $((0666 & ~$(umask))))" "$tmp" \
    && mv -T -- "$tmp" "$file"; then
    return 0
  fi
  rm -f -- "$tmp"
  return 1
}
