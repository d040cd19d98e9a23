"""The package's tests run from the checkout (models/ found as the command finds them) against
the installed package (scripts/python.sh) and the built command, target/release/fipm."""

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session", autouse=True)
def in_checkout():
    os.chdir(ROOT)
    yield


@pytest.fixture(scope="session")
def cli():
    """`fipm` as the command line runs it, built from this checkout."""
    exe = ROOT / "target" / "release" / "fipm"
    if not exe.is_file():
        subprocess.run(["cargo", "build", "--release", "-q"], cwd=ROOT, check=True)
    return exe


def run_cli(cli, *args):
    """Runs the command; its exit status and stderr."""
    p = subprocess.run([str(cli), *map(str, args)], cwd=ROOT, capture_output=True, text=True)
    return p.returncode, p.stderr
