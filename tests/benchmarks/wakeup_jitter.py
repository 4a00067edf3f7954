"""The host's own scheduling floor for real-time figures (not a test):
one process at normal priority wakes at absolute 1 ms deadlines for 10 s
(it sleeps to within 0.1 ms of each, then polls) with nothing else running
and prints how late it woke (p50/p99/p99.9/max). A daemon's added
latency cannot be lower than this, so daemon_realtime.py's p99 is only
meaningful when this floor is well below it.

usage: python3 tests/benchmarks/wakeup_jitter.py [--seconds 10]
"""
import sys
import time

import numpy as np


def lateness_ms(seconds, period=1e-3):
    """How late one process wakes at deadlines `period` apart, in ms."""
    n = int(seconds / period)
    late = np.empty(n)
    start = time.monotonic() + 0.01
    for k in range(n):
        due = start + k * period
        while True:
            now = time.monotonic()
            if now >= due:
                break
            if due - now > 2e-4:
                time.sleep(due - now - 1e-4)  # sleep most of the way, then poll
        late[k] = (time.monotonic() - due) * 1e3
    return late


def summary(late):
    return (f"wake-up lateness over {len(late)} deadlines 1 ms apart: p50 {np.percentile(late, 50):.3f} ms, "
            f"p99 {np.percentile(late, 99):.3f} ms, p99.9 {np.percentile(late, 99.9):.3f} ms, max {late.max():.3f} ms")


if __name__ == "__main__":
    seconds = float(sys.argv[sys.argv.index("--seconds") + 1]) if "--seconds" in sys.argv else 10.0
    print(summary(lateness_ms(seconds)))
