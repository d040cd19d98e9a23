"""docs/python.md's blocks are python/examples/notebook.py, and it runs."""

import os
import re
import subprocess
import sys

from conftest import ROOT


def test_every_python_block_of_the_page_is_in_the_script():
    doc = (ROOT / "docs" / "python.md").read_text()
    script = (ROOT / "python" / "examples" / "notebook.py").read_text()
    blocks = re.findall(r"```python\n(.*?)```", doc, re.S)
    assert len(blocks) == 5
    body = script.split('"""\n\n', 1)[1]
    assert body == "\n\n\n".join(b.rstrip("\n") for b in blocks) + "\n"


def test_the_notebook_script_runs(tmp_path):
    env = dict(os.environ, FIPM_OUT=str(tmp_path))
    p = subprocess.run(
        [sys.executable, str(ROOT / "python" / "examples" / "notebook.py")],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=600,
    )
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "walk.png").stat().st_size > 10_000
    assert (tmp_path / "study" / "results.csv").is_file()
    # the capture-point stander against the FIPM: both hold 50 N; the stander falls to 400 N
    last = p.stdout.strip().splitlines()[-3:]
    assert [l.split()[:3] for l in last] == [
        ["50", "False", "False"], ["150", "False", "False"], ["400", "True", "False"]
    ], p.stdout
