"""Renders `dnfkit report` for a simulated recording and for cleaned files,
then checks the folder: every image the page shows exists and is a valid
PNG/SVG of plausible size, the page references only files that exist and
nothing on the network. Also: the sampling rate comes from a cleaned file's
time column, and the axes (axes.json) of a recording with a start-up
transient are scaled on the data after the warm-up, with units.

usage: check_report.py DNFKIT
"""
import json
import os
import re
import struct
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "support"))
from checks import Checks  # noqa: E402

check = Checks()
import xml.etree.ElementTree as ET

DNFKIT = os.path.abspath(sys.argv[1])



def run(*args):
    p = subprocess.run([DNFKIT, *map(str, args)], capture_output=True, text=True)
    return p


def check_folder(folder, expect_images, label):
    html = open(os.path.join(folder, "index.html"), encoding="utf-8").read()
    refs = re.findall(r'(?:src|href)="([^"]+)"', html)
    check(not re.search(r"(https?:)?//", " ".join(refs)) and "http" not in html.lower().replace("<!doctype html>", ""),
          f"{label}: no network reference")
    missing = [r for r in refs if not os.path.isfile(os.path.join(folder, r))]
    check(not missing, f"{label}: every referenced file exists {missing}")
    images = [r for r in refs if r.endswith((".png", ".svg"))]
    check(len(images) >= expect_images, f"{label}: {len(images)} image references (>= {expect_images})")
    for name in sorted(set(images)):
        path = os.path.join(folder, name)
        size = os.path.getsize(path)
        if name.endswith(".png"):
            with open(path, "rb") as f:
                head = f.read(24)
            ok = head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR"
            width, height = struct.unpack(">II", head[16:24]) if ok else (0, 0)
            # A plot with axes, text and a trace is tens of kB; a blank or
            # broken one is a few hundred bytes.
            check(ok and width >= 600 and height >= 300 and 10_000 < size < 5_000_000,
                  f"{label}: {name} is a PNG {width}x{height}, {size} bytes")
        else:
            try:
                root = ET.parse(path).getroot()
                ok = root.tag.endswith("svg")
                paths = sum(1 for e in root.iter() if e.tag.endswith(("path", "polyline", "line")))
            except ET.ParseError:
                ok, paths = False, 0
            check(ok and paths > 20 and 10_000 < size < 10_000_000,
                  f"{label}: {name} is an SVG with {paths} drawn elements, {size} bytes")
    for figure in ("traces", "zoom", "psd", "p300", "weights"):
        check(any(figure in i for i in images), f"{label}: has a {figure} figure")


import atexit, shutil  # noqa: E402
work = tempfile.mkdtemp(prefix="dnfkit-report-")
atexit.register(shutil.rmtree, work, ignore_errors=True)
os.chdir(work)
p = run("report", "simulated", "--seconds", 40)
check(p.returncode == 0, f"report of a simulation: {p.stderr.strip()}")
if p.returncode == 0:
    check_folder("simulated", 12, "simulation")
    html = open("simulated/index.html").read()
    check("nan" not in html.lower(), "simulation: no NaN in the page")
    check("snr.svg" in html, "simulation: has the SNR figure")

for seed in (1, 2):
    run("sim", "-o", f"s{seed}.tsv", "--seconds", 30, "--seed", seed)
    run("clean", f"s{seed}.tsv", "-o", f"s{seed}-clean.tsv", "--fs", 250, "-q",
        "--weight-distances", f"s{seed}-clean.weights.tsv")
p = run("report", "files", "--from", "s1-clean.tsv", "s2-clean.tsv", "--fs", 250, "--start", 7)
check(p.returncode == 0, f"report --from two cleaned files: {p.stderr.strip()}")
if p.returncode == 0:
    check_folder("files", 22, "two files")
# A rerun replaces an earlier report; a foreign folder is refused untouched.
p = run("report", "files", "--from", "s1-clean.tsv", "--fs", 250)
check(p.returncode == 0 and not os.path.exists("files/r2-traces.png"), "rerun replaces the earlier report")
os.mkdir("mine")
open("mine/notes.txt", "w").write("keep")
p = run("report", "mine", "--from", "s1-clean.tsv", "--fs", 250)
check(p.returncode != 0 and "not an earlier dnfkit report" in p.stderr and os.listdir("mine") == ["notes.txt"],
      "a foreign folder is refused and left as it was")
p = run("report", "bad", "--from", "s1.tsv", "--fs", 250)
check(p.returncode != 0 and "s1.tsv: no cleaned channel" in p.stderr and not os.path.exists("bad"),
      f"raw (uncleaned) input is refused: {p.stderr.strip()}")

# A folder named with a trailing slash, as a shell completes it (issue 35).
p = run("report", "slashed/", "--from", "s1-clean.tsv", "--fs", 250)
check(p.returncode == 0 and os.path.isfile("slashed/index.html") and not any(n.startswith(".") for n in os.listdir(".")),
      f"report DIR/ with a trailing slash: {p.stderr.strip()}")

# The sampling rate of a file `dnfkit clean` wrote comes from its time column.
p = run("report", "inferred", "--from", "s1-clean.tsv")
check(p.returncode == 0, f"report --from a cleaned file without --fs: {p.stderr.strip()}")
p = run("psd", "s1-clean.tsv", "--column", "dnf", "--json")
fs = json.loads(p.stdout).get("fs") if p.returncode == 0 else None
check(fs is not None and abs(fs - 250) < 1e-6, f"psd of a cleaned file without --fs: fs {fs} {p.stderr.strip()}")
lines = open("s1-clean.tsv").read().splitlines()
bad_line = 101  # 1-based, the header is line 1
fields = lines[bad_line - 1].split("\t")
fields[0] = repr(float(fields[0]) + 0.5)
lines[bad_line - 1] = "\t".join(fields)
open("gap.tsv", "w").write("\n".join(lines) + "\n")
p = run("report", "gap", "--from", "gap.tsv")
check(p.returncode != 0 and f"gap.tsv:{bad_line}:" in p.stderr and "not uniform" in p.stderr
      and not os.path.exists("gap"), f"a non-uniform time column is refused at its line: {p.stderr.strip()}")
p = run("report", "gap", "--from", "gap.tsv", "--fs", 250)
check(p.returncode == 0, f"--fs wins over a non-uniform time column: {p.stderr.strip()}")

# A DC offset, as real amplifiers have, makes the pre-filters ring for the
# first seconds: tens of mV against tens of uV after.
rows = [l.split("\t") for l in open("s1.tsv").read().splitlines()]
header = rows[0]
inner, outer = header.index("inner"), header.index("outer")
with open("offset.tsv", "w") as f:
    f.write("\t".join(header) + "\n")
    for r in rows[1:]:
        r[inner] = repr(float(r[inner]) + 0.05)
        r[outer] = repr(float(r[outer]) - 0.03)
        f.write("\t".join(r) + "\n")
p = run("clean", "offset.tsv", "-o", "offset-clean.tsv", "--fs", 250, "-q",
        "--weight-distances", "offset-clean.weights.tsv")
check(p.returncode == 0, f"clean a recording with a DC offset: {p.stderr.strip()}")
p = run("report", "offset", "--from", "offset-clean.tsv")
check(p.returncode == 0, f"report of a recording with a DC offset: {p.stderr.strip()}")
axes = {}
if p.returncode == 0:
    check_folder("offset", 8, "DC offset")
    axes = {f["figure"]: f["panels"] for f in json.load(open("offset/axes.json"))}
columns = {}
cleaned = [l.split("\t") for l in open("offset-clean.tsv").read().splitlines()]
for k, label in enumerate(cleaned[0]):
    columns[label] = [float(r[k]) for r in cleaned[1:]]
volts = {"mV": 1e-3, "uV": 1e-6, "nV": 1e-9}
warmup = 7.0  # s, `dnfkit clean`'s default warm-up at 250 Hz, rounded up
traces = axes.get("r1-traces", [])
check(len(traces) == 4, f"DC offset: the whole-run traces have 4 panels ({len(traces)})")
# The file's labels: the input's inner and outer, and what is cleaned of inner.
for panel, label in zip(traces, ("inner", "outer", "inner_remover", "inner_dnf")):
    unit = volts.get(panel["y_label"])
    check(unit is not None, f"DC offset: traces '{panel['title']}' has a voltage unit ({panel['y_label']!r})")
    if unit is None:
        continue
    x, t = columns[label], columns["time"]
    settled = sorted(abs(v) for v, ti in zip(x, t) if ti >= warmup)
    transient = max(abs(v) for v, ti in zip(x, t) if ti < warmup)
    lo, hi = (v * unit for v in panel["y"])
    # The axis covers the settled run (its 99th percentile at least) and is
    # not stretched by the transient.
    typical = settled[int(0.99 * len(settled))]
    if label == "inner_remover" and max(settled) == 0.0:
        # The do-no-harm guard applied none of the remover (the DNF, its
        # running RMS still full of the offset's transient, found no noise):
        # a flat trace gets a small axis of its own.
        check(max(abs(lo), abs(hi)) < 1e-6, f"DC offset: a flat remover trace gets a small axis ({lo:.3g}..{hi:.3g} V)")
        continue
    check(hi - lo < 10 * max(settled) and max(abs(lo), abs(hi)) >= typical,
          f"DC offset: traces '{label}' y range {lo:.3g}..{hi:.3g} V fits the settled run "
          f"(99 % below {typical:.3g} V, all below {max(settled):.3g} V)")
    if label != "inner_remover":  # the DNF does not learn in the warm-up: no transient
        check(transient > max(abs(lo), abs(hi)),
              f"DC offset: traces '{label}' transient {transient:.3g} V lies outside {lo:.3g}..{hi:.3g} V")
    check(panel["shade"] == [0, warmup], f"DC offset: traces '{label}' shades the warm-up ({panel['shade']})")
zoom = axes.get("r1-zoom", [])
check(zoom and zoom[0]["x"][0] >= warmup, f"DC offset: the zoom lies after the warm-up ({zoom and zoom[0]['x']})")
for name, panels in axes.items():
    for panel in panels:
        check(panel["y_label"].strip() != "", f"DC offset: {name} '{panel['title']}' labels its y axis")

# The P300 panels draw their amplitudes in a voltage unit.
if os.path.exists("simulated/axes.json"):
    p300 = {f["figure"]: f["panels"] for f in json.load(open("simulated/axes.json"))}.get("r1-p300", [])
    check(len(p300) == 4 and all(p["y_label"] in volts for p in p300),
          f"simulation: the P300 panels have units {[p['y_label'] for p in p300]}")
else:
    check(False, "simulation: the report has axes.json")

check(not [n for n in os.listdir(".") if ".tmp-" in n], "no staging folder left behind")
check.finish()
