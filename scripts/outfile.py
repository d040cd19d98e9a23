"""A script's output file, written whole and never through a link left at a name.

A fixed temporary name (FILE.partial) is opened through any symbolic link someone left there,
and the write lands wherever it points. `tempfile.mkstemp` creates a file of its own beside
the target (O_EXCL: nothing that was there is opened), and `os.replace` renames it over the
target, so a reader sees the old file or the new one, and a link at the target itself is
replaced, not followed. A write that fails removes its own temporary file and nothing else.
"""

import contextlib
import os
import tempfile


def replace(path, write, binary=False):
    """Calls write(f) on a new file beside `path`, then renames it over `path`."""
    folder, base = os.path.split(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{base}.")
    try:
        with os.fdopen(fd, "wb" if binary else "w", **({} if binary else {"encoding": "utf-8"})) as f:
            write(f)
        # mkstemp's file is the owner's alone; an output is as readable as any other file.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_text(path, text):
    """`path` holds `text` (UTF-8)."""
    replace(path, lambda f: f.write(text))


def save_figure(fig, path, **savefig):
    """`path` holds `fig`, in the format its extension names."""
    fmt = os.path.splitext(path)[1][1:]
    replace(path, lambda f: fig.savefig(f, format=fmt, **savefig), binary=True)
