# Sourced by the shell scripts that write files (the shell side of scripts/outfile.py).
#   to FILE COMMAND [ARGS...]
# COMMAND's stdout into FILE, written whole and only when the command succeeds: into a new
# file beside it that mktemp creates (never through a link someone left at a fixed name),
# then renamed over FILE (a link at FILE is replaced, not followed). A command that fails
# leaves FILE as it was and removes only its own temporary file.
to() {
  local file=$1 tmp
  shift
  tmp=$(mktemp "$file.XXXXXX")
  "$@" > "$tmp" || { rm -f "$tmp"; return 1; }
  chmod a+r "$tmp"
  mv "$tmp" "$file"
}
