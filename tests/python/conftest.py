"""Shared fixtures of the Python binding tests.

ctest runs them with PYTHONPATH set to the build's python/ folder and
DNFKIT_TOOL naming the `dnfkit` command line built from the same tree, so
that every comparison is against the C++ tool of this very build, never
against stored numbers. Data come from `dnfkit sim` or numpy.
"""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import dnfkit

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def tool():
    path = os.environ.get("DNFKIT_TOOL")
    if not path:
        pytest.skip("DNFKIT_TOOL (the dnfkit command line) not set; ctest sets it")
    assert Path(path).is_file(), path
    return path


def run_tool(tool, *args):
    """Runs `dnfkit ARGS`; returns stdout, failing with its stderr."""
    p = subprocess.run([tool, *map(str, args)], capture_output=True, text=True)
    assert p.returncode == 0, f"dnfkit {' '.join(map(str, args))}: {p.stderr}"
    return p.stdout


def read_tsv(path):
    """A TSV of dnfkit (shortest round-trip numbers) as {label: float64 array}, read with Python's
    correctly rounded float(), so that the numbers are exactly the tool's doubles."""
    with open(path) as f:
        header = f.readline().rstrip("\n").split("\t")
        rows = [[float(v) for v in line.split("\t")] for line in f if line.strip()]
    data = np.array(rows, dtype=np.float64).reshape(len(rows), len(header))
    return {h: data[:, i].copy() for i, h in enumerate(header)}


def run_json(tool, *args):
    return json.loads(run_tool(tool, *args))


@pytest.fixture(scope="session")
def sim(tool, tmp_path_factory):
    """40 s of the ring simulation at 250 Hz from `dnfkit sim`: (path, columns)."""
    path = tmp_path_factory.mktemp("sim") / "sim.tsv"
    run_tool(tool, "sim", "-o", path, "--seconds", 40, "--seed", 3)
    return path, read_tsv(path)


@pytest.fixture(scope="session")
def sim_edf(tool, tmp_path_factory):
    """The same kind of recording as EDF+ (inner, outer, trigger, clean, noise in uV; P300 annotations)."""
    path = tmp_path_factory.mktemp("edf") / "sim.edf"
    run_tool(tool, "sim", "-o", path, "--seconds", 40, "--seed", 5)
    return path


def identical(a, b):
    """Bit-for-bit equal float arrays (NaN equal to NaN)."""
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    bits = np.uint64 if a.itemsize == 8 else np.uint32
    return bool(np.array_equal(a.view(bits), b.view(bits)))


def chunks(n, sizes):
    """Slices over range(n) of the sizes in turn (the last one cut at n)."""
    i, k = 0, 0
    while i < n:
        m = sizes[k % len(sizes)]
        yield slice(i, min(i + m, n))
        i, k = i + m, k + 1
