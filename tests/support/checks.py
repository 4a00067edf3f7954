"""What the Python end-to-end checks share: a pass/fail line per check and
the exit status."""
import sys
import time


def kill_all(processes):
    """Kills and reaps every one of `processes` still running (a check's daemons and clients at its end)."""
    for p in processes:
        if p.poll() is None:
            p.kill()
            p.wait()


def wait_for(predicate, seconds):
    """predicate()'s first true value within `seconds` (polled every 0.1 s), else its last value."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(0.1)
    return predicate()


class Checks:
    def __init__(self):
        self.failures = 0

    def __call__(self, ok, what):
        print(("ok: " if ok else "FAIL: ") + what, flush=True)
        self.failures += not ok

    def finish(self):
        print(f"{self.failures} failure(s)")
        sys.exit(1 if self.failures else 0)
