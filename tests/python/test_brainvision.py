"""BrainVision (issue 38): dnfkit reads what an independent writer (made from the specification, read
back by MNE) writes, the same samples as MNE; cleaning it gives what cleaning the same data from a
table gives; and MNE reads the BrainVision that `dnfkit clean` writes, labels and markers kept."""

import datetime

import mne
import numpy as np
import pytest

import brainvision_writer
import dnfkit
from conftest import read_tsv, run_tool

FS = 250.0
N = 250 * 30


def signals(seed=3):
    rng = np.random.default_rng(seed)
    ring = rng.standard_normal(N) * 20.0  # uV
    cz = rng.standard_normal(N) * 5.0 + 0.8 * ring
    return np.vstack([cz, ring])


MARKERS = [("Stimulus", "S  1" if k % 2 else "S  2", 2000 + 300 * k) for k in range(12)] + [("Response", "R 16", 6000)]


@pytest.mark.parametrize("binary, resolution", [("INT_16", 0.1), ("INT_32", 0.05), ("IEEE_FLOAT_32", 1.0)])
@pytest.mark.parametrize("orientation", ["MULTIPLEXED", "VECTORIZED"])
def test_reads_the_samples_and_markers_mne_reads(tmp_path, binary, resolution, orientation):
    stem = str(tmp_path / "rec")
    header, _, _ = brainvision_writer.write(stem, ["Cz", "Ring"], ["µV", "µV"], [resolution, resolution], signals(), FS,
                                            MARKERS, binary, orientation)
    theirs = mne.io.read_raw_brainvision(header, preload=True, verbose="ERROR")
    ours = dnfkit.read_recording(header)
    # The writer as MNE reads it: the signals to within half a resolution step.
    assert np.max(np.abs(theirs.get_data() * 1e6 - signals())) <= resolution / 2 + 1e-4
    assert ours["fs"] == FS and ours["labels"] == ["Cz", "Ring"] and ours["units"] == ["V", "V"]
    # The same numbers as MNE's (each stored integer times its resolution in volts).
    assert np.allclose(ours["data"], theirs.get_data(), rtol=1e-12, atol=1e-18)
    described = [d for d in theirs.annotations.description if not d.startswith("New Segment")]
    assert [t for _, t in ours["events"]] == described
    onsets = [o for o, d in zip(theirs.annotations.onset, theirs.annotations.description) if not d.startswith("New Segment")]
    assert [s for s, _ in ours["events"]] == [round(o * FS) for o in onsets]


def test_cleaning_it_equals_cleaning_the_same_table(tool, tmp_path):
    stem = str(tmp_path / "rec")
    header, _, _ = brainvision_writer.write(stem, ["Cz", "Ring"], ["µV", "µV"], [0.1, 0.1], signals(), FS, MARKERS)
    data = dnfkit.read_recording(header)["data"]
    table = tmp_path / "rec.tsv"
    with open(table, "w") as f:
        f.write("Cz\tRing\n")
        for a, b in data.T:
            f.write(f"{a!r}\t{b!r}\n")
    run_tool(tool, "clean", header, "-o", tmp_path / "a.tsv", "-q", "--signal-column", "Cz", "--reference-column", "Ring")
    run_tool(tool, "clean", table, "-o", tmp_path / "b.tsv", "-q", "--fs", FS, "--signal-column", "Cz",
             "--reference-column", "Ring", "--trigger-column", "0")
    a, b = read_tsv(tmp_path / "a.tsv"), read_tsv(tmp_path / "b.tsv")
    assert np.array_equal(a["Cz_dnf"], b["Cz_dnf"]) and np.array_equal(a["Cz"], b["Cz"])
    # ... and the markers made the trigger: a pulse D samples after each.
    d = dnfkit.resolve_settings(FS)["dnf.delay"]
    assert list(np.flatnonzero(a["trigger"])) == sorted(s + d for _, _, s in MARKERS)


def test_mne_reads_what_clean_writes(tool, tmp_path):
    stem = str(tmp_path / "rec")
    header, _, _ = brainvision_writer.write(stem, ["Cz", "Ring"], ["µV", "µV"], [0.1, 0.1], signals(), FS, MARKERS)
    out = tmp_path / "clean.vhdr"
    run_tool(tool, "clean", header, "-o", out, "-q", "--signal-column", "Cz", "--reference-column", "Ring",
             "--baselines", "lms")
    raw = mne.io.read_raw_brainvision(out, preload=True, verbose="ERROR")
    assert raw.ch_names == ["Cz", "Cz_dnf", "Cz_remover", "Cz_lms", "trigger", "Ring"]
    assert raw.info["meas_date"] == datetime.datetime(2024, 3, 5, 10, 20, 30, 123456, tzinfo=datetime.timezone.utc)
    described = [d for d in raw.annotations.description if not d.startswith("New Segment")]
    assert described == [f"{kind}/{text}" for kind, text, _ in MARKERS]
    cleaned = read_tsv_of(tool, tmp_path, header)
    # float32 in uV: 7 digits of every sample.
    assert np.allclose(raw.get_data(picks=["Cz_dnf"])[0], cleaned["Cz_dnf"], rtol=1e-6, atol=1e-12)
    # ... and dnfkit reads its own file back, the trigger a count.
    back = dnfkit.read_recording(out)
    assert back["units"] == ["V", "V", "V", "V", "", "V"]


def read_tsv_of(tool, tmp_path, header):
    run_tool(tool, "clean", header, "-o", tmp_path / "same.tsv", "-q", "--signal-column", "Cz", "--reference-column",
             "Ring", "--baselines", "lms")
    return read_tsv(tmp_path / "same.tsv")


def test_bad_files_are_named(tool, tmp_path):
    stem = str(tmp_path / "rec")
    header, _, eeg = brainvision_writer.write(stem, ["Cz", "Ring"], ["µV", "µV"], [0.1, 0.1], signals(), FS)
    with open(eeg, "r+b") as f:
        f.truncate(N * 4 - 3)
    with pytest.raises(RuntimeError, match="rec.vhdr: the data file holds 29997 bytes, not a whole number of 4-byte samples"):
        dnfkit.read_recording(header)
    text = open(header).read().replace("BinaryFormat=INT_16", "BinaryFormat=UINT_8")
    open(header, "w").write(text)
    line = text.splitlines().index("BinaryFormat=UINT_8") + 1
    with pytest.raises(RuntimeError, match=f"rec.vhdr:{line}: BinaryFormat = 'UINT_8': expected INT_16, INT_32 or IEEE_FLOAT_32"):
        dnfkit.read_recording(header)
