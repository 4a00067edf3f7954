"""Benchmark (not a test): a study on a Dask cluster of local worker processes against the
command line, in the same run (docs/benchmarks/README.md, "BIDS studies"). A generated study of
N recordings (tests/tools/bids_dataset.py's, longer), cleaned four ways into fresh folders:
`dnfkit bids -j 1`, `dnfkit bids -j 2`, dnfkit.bids.clean_dataset on a LocalCluster of one
worker and of two. Prints each wall time, the ratios two workers / one, and the cluster's
overhead per recording (one worker's time less the command's, over N); checks that every
folder holds the same bytes.

usage: PYTHONPATH=build/python python3 tests/benchmarks/bids_scaling.py build/tools/dnfkit
       [--recordings 24] [--seconds 240]
"""
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tools"))
import bids_dataset  # noqa: E402
import dnfkit.bids  # noqa: E402
import distributed  # noqa: E402



def tree(root):
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(Path(root).rglob("*")) if p.is_file()}


def main():
    # In a function: Dask's worker processes start by importing this file (spawn).
    TOOL = os.path.abspath(sys.argv[1])
    arg = lambda name, default: type(default)(sys.argv[sys.argv.index(name) + 1]) if name in sys.argv else default  # noqa: E731
    N, SECONDS = arg("--recordings", 24), arg("--seconds", 240)
    with tempfile.TemporaryDirectory() as work:
        work = Path(work)
        # N recordings: the generator's five, repeated as subjects 01..N (one recording each).
        bids_dataset.RECORDINGS = [(f"sub-{k + 1:02d}", None, "oddball", "edf") for k in range(N)]
        bids_dataset.write_dataset(str(work / "raw"), seconds=SECONDS)
        config = work / "study.toml"
        config.write_text(bids_dataset.CONFIG.replace("taps = 25", "taps = 50"))
        times = {}

        def timed(name, run):
            start = time.perf_counter()
            run()
            times[name] = time.perf_counter() - start
            print(f"{name:28s} {times[name]:7.2f} s", flush=True)

        timed("dnfkit bids -j 1", lambda: subprocess.run([TOOL, "bids", str(work / "raw"), str(work / "j1"), "--config",
                                                          str(config), "-j", "1"], check=True, capture_output=True))
        timed("dnfkit bids -j 2", lambda: subprocess.run([TOOL, "bids", str(work / "raw"), str(work / "j2"), "--config",
                                                          str(config), "-j", "2"], check=True, capture_output=True))
        for workers in (1, 2):
            with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                          dashboard_address=None) as cluster, distributed.Client(cluster) as client:
                timed(f"LocalCluster, {workers} worker(s)",
                      lambda: dnfkit.bids.clean_dataset(str(work / "raw"), str(work / f"w{workers}"), str(config),
                                                        client=client, executable=TOOL, progress=False))
        same = tree(work / "j1") == tree(work / "j2") == tree(work / "w1") == tree(work / "w2")
        print(f"\n{N} recordings of {SECONDS} s at 250 Hz, one channel, 50 taps; every folder the same bytes: {same}")
        print(f"two workers / one:       {times['LocalCluster, 2 worker(s)'] / times['LocalCluster, 1 worker(s)']:.2f} "
              f"(the command: -j 2 / -j 1 = {times['dnfkit bids -j 2'] / times['dnfkit bids -j 1']:.2f})")
        print(f"cluster overhead per recording: "
              f"{(times['LocalCluster, 1 worker(s)'] - times['dnfkit bids -j 1']) / N * 1000:.0f} ms")
        sys.exit(0 if same else 1)


if __name__ == "__main__":
    main()
