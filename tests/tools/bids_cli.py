#!/usr/bin/env python3
"""`dnfkit bids` on a generated 3-subject study (bids_dataset.py): the raw paths pass
bids-validator; every derivative recording holds, channel by channel, exactly what `dnfkit
clean` of the same file with the same --config writes (MNE's arrays, byte-equal); the
sidecars say what BIDS asks (dataset_description, _eeg.json with the raw one's inherited
fields and the chain's SoftwareFilters, _channels.tsv typed from the raw channels, events
moved by the delay, the summary with its provenance, the settings in code/); a second run
rewrites nothing; a changed recording alone is cleaned again; the filters; a broken
recording fails alone (exit 1) while the others are cleaned; --json lines.

usage: bids_cli.py DNFKIT"""
import json
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "support"))
from bids_dataset import CONFIG, write_dataset  # noqa: E402
from checks import Checks  # noqa: E402

import mne  # noqa: E402
from bids_validator import BIDSValidator  # noqa: E402

mne.set_log_level("ERROR")
DNFKIT = os.path.abspath(sys.argv[1])
check = Checks()
work = tempfile.mkdtemp(prefix="dnfkit-bids-")
os.chdir(work)


def run(*args):
    return subprocess.run([DNFKIT, *args], capture_output=True, text=True)


def read_raw(path):
    if path.endswith(".vhdr"):
        return mne.io.read_raw_brainvision(path, preload=True)
    if path.endswith(".bdf"):
        return mne.io.read_raw_bdf(path, preload=True)
    return mne.io.read_raw_edf(path, preload=True)


def files_and_times(root):
    out = {}
    for folder, _, names in os.walk(root):
        for n in names:
            p = os.path.join(folder, n)
            out[os.path.relpath(p, root)] = os.stat(p).st_mtime_ns
    return out


try:
    recordings = write_dataset("raw", seconds=30)
    with open("study.toml", "w") as f:
        f.write(CONFIG)
    validator = BIDSValidator()
    bad = [p for p in recordings + ["dataset_description.json", "participants.tsv", "task-oddball_eeg.json"]
           if not validator.is_bids("/" + p)]
    check(not bad, f"the raw dataset's paths pass bids-validator ({len(recordings)} recordings; failing: {bad})")

    first = run("bids", "raw", "out", "--config", "study.toml")
    check(first.returncode == 0 and first.stdout.strip().endswith("5 of 5 cleaned, 0 skipped, 0 failed"),
          f"dnfkit bids cleans the study: {first.stdout.strip().splitlines()[-1:]} {first.stderr[-300:]}")

    description = json.load(open("out/dataset_description.json"))
    check(description["DatasetType"] == "derivative" and description["GeneratedBy"][0]["Name"] == "dnfkit"
          and description["GeneratedBy"][0].get("Version") and "code/dnfkit/study.toml" in
          description["GeneratedBy"][0]["Description"] and description["SourceDatasets"][0]["URL"].endswith("/raw")
          and description["BIDSVersion"] == "1.8.0", f"dataset_description.json: {description}")
    check(open("out/code/dnfkit/study.toml").read() == CONFIG, "the settings are copied into the derivatives")

    for rel in recordings:
        folder, name = os.path.split(rel)
        ext = os.path.splitext(name)[1]
        stem = name[: -len("_eeg" + ext)]
        derived = os.path.join("out", folder, f"{stem}_desc-dnfkit_eeg{ext}")
        reference = f"reference{ext}"
        ref = run("clean", os.path.join("raw", rel), "-o", reference, "--config", "study.toml", "-q")
        got, want = read_raw(derived), read_raw(reference)
        same = got.ch_names == want.ch_names and np.array_equal(got.get_data(), want.get_data())
        check(ref.returncode == 0 and same and "Cz_dnf" in got.ch_names,
              f"{rel}: every channel equals dnfkit clean's of the same file and --config ({got.ch_names})")

        sidecar = json.load(open(os.path.join("out", folder, f"{stem}_desc-dnfkit_eeg.json")))
        dnf = sidecar["SoftwareFilters"]["dnfkit"]
        delay = dnf["DelaySamples"]
        check(sidecar["TaskName"] in ("oddball", "rest") and sidecar["PowerLineFrequency"] == 50
              and sidecar["SamplingFrequency"] == 250 and dnf["SettingsFile"] == "code/dnfkit/study.toml"
              and dnf["Channels"]["Cz"]["Taps"] == 25 and delay == 12
              and sidecar["EEGReference"] == ("linked mastoids" if rel.startswith("sub-01") else "Fz"),
              f"{rel}: the sidecar inherits the raw fields and describes the chain ({sidecar})")
        rows = [line.rstrip("\n").split("\t") for line in open(os.path.join("out", folder, f"{stem}_desc-dnfkit_channels.tsv"))]
        types = {r[0]: r[1] for r in rows[1:]}
        check(rows[0][:3] == ["name", "type", "units"] and [r[0] for r in rows[1:]] == got.ch_names
              and types["Cz_dnf"] == "EEG" and types["Cz_reference"] == "EMG" and types["trigger"] == "TRIG"
              and types["Cz_remover"] == "MISC" and sidecar["EEGChannelCount"] == sum(t == "EEG" for t in types.values()),
              f"{rel}: channels.tsv names the file's channels with their types ({types})")
        raw_events = np.loadtxt(os.path.join("raw", folder, f"{stem}_events.tsv"), skiprows=1, usecols=0)
        events = np.loadtxt(os.path.join("out", folder, f"{stem}_desc-dnfkit_events.tsv"), skiprows=1, usecols=0)
        check(np.allclose(events - raw_events, delay / 250, atol=1e-6),
              f"{rel}: the events are the raw ones moved by the delay, {delay} samples")
        summary = json.load(open(os.path.join("out", folder, f"{stem}_desc-dnfkit_summary.json")))
        check(summary["provenance"]["input"] == rel and "guard" in summary["channels"][0]
              and "wall_s" not in summary and summary["channels"][0]["output"].startswith(folder),
              f"{rel}: the summary holds the guard's readings and the provenance, no timing")

    before = files_and_times("out")
    second = run("bids", "raw", "out", "--config", "study.toml")
    check(second.returncode == 0 and second.stdout.strip().endswith("0 of 5 cleaned, 5 skipped, 0 failed")
          and files_and_times("out") == before, f"a second run rewrites nothing: {second.stdout.strip().splitlines()[-1:]}")

    # A changed recording (one sample's bytes) is cleaned again, alone.
    changed = os.path.join("raw", recordings[0])
    data = bytearray(open(changed, "rb").read())
    data[-200] ^= 1
    open(changed, "wb").write(bytes(data))
    third = run("bids", "raw", "out", "--config", "study.toml")
    after = files_and_times("out")
    rewritten = sorted(k for k in after if after[k] != before.get(k))
    check(third.stdout.strip().endswith("1 of 5 cleaned, 4 skipped, 0 failed")
          and all(k.startswith("sub-01/") for k in rewritten) and rewritten,
          f"a changed recording alone is cleaned again ({rewritten})")

    listed = lambda *flags: run("bids", "raw", "x", "--config", "study.toml", "--list", *flags).stdout.split()  # noqa: E731
    check(listed("--participant-label", "02") == recordings[1:3] and listed("--task", "rest") == [recordings[4]]
          and listed("--session", "2") == [recordings[2]] and listed("--participant-label", "01,03", "--task", "oddball")
          == [recordings[0], recordings[3]], "the BIDS app filters: --participant-label, --task, --session")

    # A broken recording fails alone; the run says so and exits 1.
    shutil.copytree("raw", "raw-broken")
    open(os.path.join("raw-broken", recordings[2]), "wb").write(b"0       not an EDF")
    broken = run("bids", "raw-broken", "out-broken", "--config", "study.toml")
    check(broken.returncode == 1 and broken.stdout.strip().endswith("4 of 5 cleaned, 0 skipped, 1 failed")
          and recordings[2] in broken.stderr and os.path.exists(
              os.path.join("out-broken", recordings[3].replace("_eeg.vhdr", "_desc-dnfkit_summary.json"))),
          f"a broken recording fails alone: exit {broken.returncode}, {broken.stdout.strip().splitlines()[-1:]}, "
          f"{broken.stderr.strip()[:200]}")

    lines = run("bids", "raw", "out-json", "--config", "study.toml", "--json", "-j", "2").stdout.splitlines()
    parsed = [json.loads(x) for x in lines]
    check(len(parsed) == 5 and sorted(p["done"] for p in parsed) == [1, 2, 3, 4, 5]
          and all(p["status"] == "cleaned" and p["of"] == 5 for p in parsed),
          f"--json: a line per recording ({lines[:1]})")
    same_bytes = all(open(os.path.join("out-json", k), "rb").read() == open(os.path.join("out", k), "rb").read()
                     for k in files_and_times("out"))
    check(same_bytes and set(files_and_times("out-json")) == set(files_and_times("out")),
          "two recordings at once (-j 2) write the same files, byte for byte")

    usage = run("bids", "raw", "out2", "--config", "study.toml", "--desc", "a-b")
    nodesc = run("bids", "nowhere", "out2", "--config", "study.toml")
    with open("nochannels.toml", "w") as f:
        f.write("[dnf]\ntaps = 25\n")
    nochan = run("bids", "raw", "out2", "--config", "nochannels.toml")
    check(usage.returncode == 2 and nodesc.returncode == 2 and "not a folder" in nodesc.stderr and nochan.returncode == 2
          and "[[channel]]" in nochan.stderr, f"bad usage exits 2 with a message ({nodesc.stderr.strip()}; "
          f"{nochan.stderr.strip()})")
finally:
    os.chdir("/")
    shutil.rmtree(work, ignore_errors=True)
check.finish()
