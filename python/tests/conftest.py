"""Fixtures of the Python package's tests. ctest runs them (python/tests/CMakeLists.txt) with
PYTHONPATH set to the build tree's package, PORESIFT_CLI to the `poresift` command and
PORESIFT_SOURCE_DIR to the repository; by hand:

    PYTHONPATH=build/release/python PORESIFT_CLI=build/release/apps/poresift/poresift \
        /usr/bin/python3 -m pytest python/tests
"""
import json
import os
import subprocess
from pathlib import Path

import pytest

SOURCE = Path(os.environ.get("PORESIFT_SOURCE_DIR", Path(__file__).resolve().parents[2]))
INPUTS = SOURCE / "tests" / "regression" / "inputs"


@pytest.fixture(scope="session")
def cli():
    """Runs the poresift command; returns its CompletedProcess (text)."""
    exe = os.environ.get("PORESIFT_CLI", str(SOURCE / "build" / "release" / "apps" / "poresift" / "poresift"))
    if not Path(exe).exists():
        pytest.fail(f"the poresift command is not at {exe}: build it, or set PORESIFT_CLI")

    def run(*args, check=True):
        p = subprocess.run([exe, *map(str, args)], capture_output=True, text=True)
        if check and p.returncode != 0:
            raise AssertionError(f"poresift {' '.join(map(str, args))} exited {p.returncode}: {p.stderr}")
        return p

    return run


@pytest.fixture(scope="session")
def settled_bed_path():
    """400 spheres settled under gravity, w = 0.2 (tests/regression/README.md says how it was made)."""
    return INPUTS / "settled_w0.2_400.csv"


@pytest.fixture(scope="session")
def lattice_bed_path():
    """Three jittered layers of 5 mm spheres, periodic in x and y."""
    return INPUTS / "lattice_bed.csv"


def read_json(path):
    return json.loads(Path(path).read_text())


# Keys that measure the machine, not the result (tests/regression/golden.py's VOLATILE_KEYS), and
# the labels of where a run wrote.
VOLATILE = {"wall_time", "wall_s", "fine_steps_per_second", "steps_per_second", "elapsed_s", "seconds", "stepping_s",
            "wall_time_s", "threads", "out", "resumed_from_step", "particle_steps_per_second", "build_s", "throughput",
            "cpu_s"}


def stable(d):
    """A summary without the machine's numbers."""
    if isinstance(d, dict):
        return {k: stable(v) for k, v in d.items() if k not in VOLATILE}
    if isinstance(d, list):
        return [stable(v) for v in d]
    return d
