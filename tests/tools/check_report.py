"""Renders `dnfkit report` for a simulated recording and for cleaned files,
then checks the folder: every image the page shows exists and is a valid
PNG/SVG of plausible size, the page references only files that exist and
nothing on the network.

usage: check_report.py DNFKIT
"""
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
check(p.returncode != 0 and "no report column" in p.stderr and not os.path.exists("bad"),
      f"raw (uncleaned) input is refused: {p.stderr.strip()}")
check(not [n for n in os.listdir(".") if ".tmp-" in n], "no staging folder left behind")
check.finish()
