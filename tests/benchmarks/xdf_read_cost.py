"""Benchmark (not a test): what reading an XDF costs beside cleaning it (issue 38's target: reading a
64-channel XDF costs less than 20 % of cleaning it). Writes a session of 64 channels at 250 Hz
(float32 microvolts, chunked, jittered stamps, a marker stream) with the writer of the tests, then
times dnfkit.read_recording against `dnfkit clean` of every channel in one pass, both on this
machine in the same run.

usage: PYTHONPATH=build/python python3 tests/benchmarks/xdf_read_cost.py build/tools/dnfkit [--minutes 10]
"""
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
import dnfkit  # noqa: E402
import xdf_writer  # noqa: E402

TOOL = os.path.abspath(sys.argv[1])
MINUTES = float(sys.argv[sys.argv.index("--minutes") + 1]) if "--minutes" in sys.argv else 10.0
FS, CHANNELS = 250.0, 64
n = int(MINUTES * 60 * FS)
rng = np.random.default_rng(1)
with tempfile.TemporaryDirectory() as work:
    path = os.path.join(work, "session.xdf")
    labels = [f"E{k + 1}" for k in range(CHANNELS)]
    w = xdf_writer.Writer()
    w.header(1, xdf_writer.stream_header("amp", "EEG", CHANNELS, FS, "float32", labels, ["microvolts"] * CHANNELS))
    w.header(2, xdf_writer.stream_header("markers", "Markers", 1, 0, "string"))
    stamps = 100.0 + np.arange(n) / FS + rng.uniform(0, 0.002, n)
    for first in range(0, n, 2500):
        block = (rng.standard_normal((min(2500, n - first), CHANNELS)) * 20).astype(np.float32)
        w.samples(1, "float32", stamps[first:first + len(block)], block)
    w.samples(2, "string", list(100.0 + np.arange(1.0, MINUTES * 60, 1.0)), ["S"] * int(MINUTES * 60 - 1))
    w.save(path)
    start = time.perf_counter()
    rec = dnfkit.read_recording(path)
    read = time.perf_counter() - start
    assert rec["data"].shape == (CHANNELS, n)
    # Every even channel cleaned against the odd one beside it: 32 chains, one pass.
    config = os.path.join(work, "cap.toml")
    with open(config, "w") as f:
        for k in range(0, CHANNELS, 2):
            f.write(f'[[channel]]\nlabel = "C{k}"\nsignal = "E{k + 1}"\nreference = "E{k + 2}"\n')
    start = time.perf_counter()
    subprocess.run([TOOL, "clean", path, "-o", os.path.join(work, "out.tsv"), "--config", config, "-q"], check=True,
                   capture_output=True)
    clean = time.perf_counter() - start
    size = os.path.getsize(path) / 1e6
print(f"{CHANNELS} channels x {MINUTES:g} min at {FS:g} Hz ({size:.0f} MB): read {read:.2f} s, "
      f"clean (32 chains, reading included) {clean:.2f} s: reading is {100 * read / clean:.1f} % of cleaning")
