"""A fuzz of `dnfkit clean`'s flag values (issue 35): every option its --help
lists, with the values 0, -1, 1e300, "" and "abc" (flags as --flag=VALUE),
on a 10 s simulated recording. Each run must end with exit 0 (a value that
is valid), 1 (bad data) or 2 (bad usage), never a signal or an abort
(>= 128); a failure must say why on stderr as "dnfkit: error: ..." (no
"terminate called"), and a summary never prints nan. A whole number or a
number option must refuse "abc" and "" as bad usage (exit 2), a whole
number -1 too.

usage: flag_fuzz.py DNFKIT
"""
import os
import re
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from checks import Checks  # noqa: E402

check = Checks()
DNFKIT = os.path.abspath(sys.argv[1])
VALUES = ["0", "-1", "1e300", "", "abc"]
# The rest of each command line, without the option under test.
BASE = {"--output": ["-o", "out.tsv"], "--fs": ["--fs", "250"], "--quiet": ["-q"]}


def options(help_text):
    """(long name, type or None for a flag) of every option of `help_text`'s Options: section."""
    found = []
    section = help_text.split("\nOptions:\n", 1)[1]
    for line in section.splitlines():
        m = re.match(r"^  ((?:--?[\w-]+,)*--?[\w-]+)(?: ([A-Z]+))?", line)
        if not m:
            continue
        names = m.group(1).split(",")
        long = next((n for n in names if n.startswith("--")), names[0])
        found.append((long, m.group(2)))
    return found


with tempfile.TemporaryDirectory() as work:
    os.chdir(work)
    sim = subprocess.run([DNFKIT, "sim", "-o", "sim.tsv", "--seconds", "10"], capture_output=True, text=True)
    check(sim.returncode == 0, f"a 10 s simulation to clean: {sim.stderr.strip()}")
    helped = subprocess.run([DNFKIT, "clean", "--help"], capture_output=True, text=True)
    found = options(helped.stdout)
    names = {n for n, _ in found}
    # The parse itself must not be what passes: the options the issue names are there, typed.
    check(len(found) >= 40 and {"--taps", "--layers", "--activation", "--prefilter-order", "--mains", "--output",
                                "--output-dir", "--fs", "--float"} <= names
          and dict(found)["--taps"] == "UINT" and dict(found)["--float"] is None,
          f"clean --help lists {len(found)} options, among them the issue's")
    runs = bad = 0
    for name, kind in found:
        if name == "--help":
            continue
        for value in VALUES:
            args = [name, value] if kind else [f"{name}={value}"]
            base = [a for k, v in BASE.items() if k != name for a in v]
            if name == "--output-dir":
                base = [a for a in base if a not in BASE["--output"]]
            command = ["clean", "sim.tsv", *base, *args]
            shown = "dnfkit " + " ".join(repr(a) if a == "" else a for a in command)
            try:
                p = subprocess.run([DNFKIT, *command], capture_output=True, text=True, errors="replace", timeout=30)
            except subprocess.TimeoutExpired:
                check(False, f"{shown}: still running after 30 s")
                bad += 1
                continue
            runs += 1
            problems = []
            if p.returncode not in (0, 1, 2):
                problems.append(f"exit {p.returncode}")
            if "terminate called" in p.stderr:
                problems.append("an abort's 'terminate called'")
            if p.returncode != 0 and not p.stderr.startswith("dnfkit"):
                problems.append("no message on stderr")
            if re.search(r"\bnan\b", p.stdout, re.IGNORECASE):
                problems.append("nan in the summary")
            if kind in ("UINT", "FLOAT", "INT") and value in ("", "abc") and p.returncode != 2:
                problems.append(f"a {kind} option took {value!r} (exit {p.returncode}, not 2)")
            if kind == "UINT" and value == "-1" and p.returncode != 2:
                problems.append(f"a whole number option took -1 (exit {p.returncode}, not 2)")
            if problems:
                bad += 1
                check(False, f"{shown}: {'; '.join(problems)}: {p.stderr.strip()[:300]}")
    check(runs >= 5 * (len(found) - 1) and bad == 0,
          f"{runs} runs of every clean option with {VALUES}: exit 0, 1 or 2 with a message, {bad} bad")
check.finish()
