"""dnfkit.mne.clean_raw on an EDF that MNE read: agrees with `dnfkit clean`'s EDF output read by MNE,
delay-compensated, annotated, with info and units preserved."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import dnfkit
from conftest import ROOT, identical, run_tool

mne = pytest.importorskip("mne")
import dnfkit.mne  # noqa: E402


@pytest.fixture(scope="module")
def raw(sim_edf):
    r = mne.io.read_raw_edf(sim_edf, preload=False, verbose=False)
    return r


def test_clean_raw_agrees_with_the_clis_edf(tool, sim_edf, raw, tmp_path):
    out = tmp_path / "cleaned.edf"
    run_tool(tool, "clean", sim_edf, "-o", out, "-q")  # signal = channel 1 (inner), reference = 2 (outer)
    cli = mne.io.read_raw_edf(out, preload=True, verbose=False)
    cleaned = dnfkit.mne.clean_raw(raw, signal="inner", reference="outer", remover=True, baselines=True)
    d = cleaned.dnfkit.delay
    assert d == dnfkit.resolve_settings(raw.info["sfreq"])["dnf.delay"] > 0
    n = raw.n_times
    # The CLI's rows lag the input by D; clean_raw's channel is on the input's time axis. Both
    # name the channels alike (issue 35).
    for name in ("inner_dnf", "inner_remover", "inner_lms", "inner_nlms", "inner_laplace"):
        a = cleaned.get_data(picks=[name])[0]
        b = cli.get_data(picks=[name])[0]
        # EDF stores 16-bit integers over each channel's range: agreement to that step (and the
        # rounding of reading the input EDF in MNE and in EDFlib).
        step = (np.max(b) - np.min(b)) / 65535
        assert np.max(np.abs(a[: n - d] - b[d:])) <= 2 * step + 1e-12, name
        assert np.all(a[n - d:] == 0)
        # ... and the alignment is that shift, not another.
        errs = [np.max(np.abs(a[: n - d - 5] - b[d + k: n - 5 + k])) for k in (-1, 0, 1)]
        assert errs[1] < errs[0] and errs[1] < errs[2], name
    # Bit for bit what dnfkit.clean gives on the data MNE read.
    data = raw.get_data(picks=["inner", "outer"])
    direct = dnfkit.clean(data[0], data[1], raw.info["sfreq"])
    assert identical(cleaned.get_data(picks=["inner_dnf"])[0][: n - d], direct["dnf"][d:])


def test_clean_raw_many_signals_in_one_call(raw):
    # Issue 35: a list of signals, each with its own references (a mapping), gives per channel
    # exactly what one call per channel gives, on one thread or several.
    refs = {"inner": "outer", "clean": ["outer", "noise"]}
    both = dnfkit.mne.clean_raw(raw, signal=["inner", "clean"], reference=refs, baselines=["lms"], taps=30, threads=2)
    assert both.ch_names == raw.ch_names + ["inner_dnf", "inner_lms", "clean_dnf", "clean_lms"]
    assert set(both.dnfkit) == {"inner", "clean"}
    one_thread = dnfkit.mne.clean_raw(raw, signal=["inner", "clean"], reference=refs, baselines=["lms"], taps=30, threads=1)
    for s, r in refs.items():
        alone = dnfkit.mne.clean_raw(raw, signal=s, reference=r, baselines=["lms"], taps=30)
        for ch in (f"{s}_dnf", f"{s}_lms"):
            assert identical(both.get_data(picks=[ch])[0], alone.get_data(picks=[ch])[0]), ch
            assert identical(one_thread.get_data(picks=[ch])[0], alone.get_data(picks=[ch])[0]), ch
    # A shared reference for every signal, and the errors a cap call can meet.
    shared = dnfkit.mne.clean_raw(raw, signal=["inner", "clean"], reference="outer", taps=30)
    assert identical(shared.get_data(picks=["inner_dnf"])[0], both.get_data(picks=["inner_dnf"])[0])
    with pytest.raises(ValueError, match="no reference given for clean"):
        dnfkit.mne.clean_raw(raw, signal=["inner", "clean"], reference={"inner": "outer"})
    with pytest.raises(ValueError, match="name: only with one signal"):
        dnfkit.mne.clean_raw(raw, signal=["inner", "clean"], reference="outer", name="x")
    with pytest.raises(ValueError, match="named twice"):
        dnfkit.mne.clean_raw(raw, signal=["inner", "inner"], reference="outer")


def test_clean_raw_keeps_info_units_and_annotations(raw):
    raw = raw.copy().rename_channels({"inner": "Cz", "outer": "Ring"})
    raw.set_annotations(raw.annotations + mne.Annotations([1.0], [0.5], ["mine"], orig_time=raw.annotations.orig_time))
    cleaned = dnfkit.mne.clean_raw(raw, taps=40)  # signal="Cz", reference="Ring"
    assert cleaned.ch_names == raw.ch_names + ["Cz_dnf"]
    assert raw.ch_names == ["Cz", "Ring", "trigger", "clean", "noise"]  # the input is untouched
    a, b = raw.info["chs"][0], cleaned.info["chs"][-1]
    for key in ("kind", "unit", "unit_mul", "coil_type", "cal", "range"):
        assert a[key] == b[key], key
    assert cleaned.get_channel_types(picks=["Cz_dnf"]) == raw.get_channel_types(picks=["Cz"])
    assert cleaned.info["sfreq"] == raw.info["sfreq"] and cleaned.info["meas_date"] == raw.info["meas_date"]
    assert cleaned.first_samp == raw.first_samp
    # The original annotations, then the warm-up and the end without output.
    desc = list(cleaned.annotations.description)
    for x in raw.annotations.description:
        assert x in desc
    warm = cleaned.annotations[desc.index(dnfkit.mne.WARMUP_DESCRIPTION)]
    end = cleaned.annotations[desc.index(dnfkit.mne.END_DESCRIPTION)]
    settings = cleaned.dnfkit
    warmup = dnfkit.resolve_settings(250.0, taps=40)["dnf.warmup"]
    assert cleaned.time_as_index(warm["onset"], use_rounding=True)[0] == 0
    assert round(warm["duration"] * 250.0) == warmup
    n = raw.n_times
    assert cleaned.time_as_index(end["onset"], use_rounding=True)[0] == n - settings.delay
    # MNE leaves the BAD_ spans out of its PSD; the DNF lowers the noise band.
    psd = cleaned.compute_psd(picks=["Cz", "Cz_dnf"], fmin=5, fmax=100, verbose=False)
    before, after = psd.get_data().sum(axis=1)
    assert after < 0.5 * before


def test_clean_raw_errors(raw):
    with pytest.raises(ValueError, match="signal channel 'Cz' is not in the recording"):
        dnfkit.mne.clean_raw(raw)
    with pytest.raises(TypeError, match="expected an mne.io.Raw"):
        dnfkit.mne.clean_raw(np.zeros(3))
    with pytest.raises(ValueError, match="baselines: 'rls'"):
        dnfkit.mne.clean_raw(raw, signal="inner", reference="outer", baselines=["rls"])
    with pytest.raises(ValueError, match="already has a channel 'clean'"):
        dnfkit.mne.clean_raw(raw, signal="inner", reference="outer", name="clean")
    with pytest.raises(ValueError, match="^clean_raw: give config or load_chain, not both"):
        dnfkit.mne.clean_raw(raw, signal="inner", reference="outer", config="c.toml", load_chain="chain.toml")


def test_clean_raw_takes_the_baselines_as_settings_too(raw):
    # Dotted and plain keys override the baselines argument (no "given twice").
    cleaned = dnfkit.mne.clean_raw(raw, signal="inner", reference="outer", **{"baselines.lms": True}, nlms=True)
    assert "lms" in cleaned.dnfkit and "nlms" in cleaned.dnfkit and "laplace" not in cleaned.dnfkit
    assert cleaned.ch_names == raw.ch_names + ["inner_dnf"]


def test_the_example_script_runs(sim_edf, tmp_path):
    # The package of this build, wherever the script runs.
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=str(Path(dnfkit.__file__).resolve().parents[1]))
    p = subprocess.run([sys.executable, str(ROOT / "examples" / "clean_with_mne.py"), str(sim_edf), "--signal", "inner",
                        "--reference", "outer", "--plot", str(tmp_path / "psd.png")],
                       capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 0, p.stderr
    assert "noise band" in p.stdout
    try:
        import matplotlib  # noqa: F401
        assert (tmp_path / "psd.png").stat().st_size > 1000
    except ImportError:
        assert "matplotlib is not installed" in p.stdout
    # Without arguments it simulates its own EDF.
    p = subprocess.run([sys.executable, str(ROOT / "examples" / "clean_with_mne.py"), "--plot", str(tmp_path / "b.png"),
                        "--seconds", "40"],
                       capture_output=True, text=True, env=env, timeout=120, cwd=tmp_path)
    assert p.returncode == 0, p.stderr


def test_clean_raw_takes_several_references(raw):
    cleaned = dnfkit.mne.clean_raw(raw, signal="inner", reference=["outer", "noise"], baselines=["regression"])
    data = raw.get_data(picks=["inner", "outer", "noise"])
    direct = dnfkit.clean(data[0], [data[1], data[2]], raw.info["sfreq"], lms=False, nlms=False, laplace=False,
                          regression=True)
    d, n = direct.delay, raw.n_times
    assert identical(cleaned.get_data(picks=["inner_dnf"])[0][: n - d], direct["dnf"][d:])
    assert identical(cleaned.get_data(picks=["inner_regression"])[0][: n - d], direct["regression"][d:])
    with pytest.raises(ValueError, match="reference channel 'ring2' is not in the recording"):
        dnfkit.mne.clean_raw(raw, signal="inner", reference=["outer", "ring2"])
