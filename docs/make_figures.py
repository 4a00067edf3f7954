#!/usr/bin/python3
"""Writes every image that README.md and docs/ link, from the shared recordings.

    /usr/bin/python3 docs/make_figures.py --tool build/tools/dnfkit --python build/python [--out docs/images]

Every figure is computed here, never drawn by hand: the cleaning by the
`dnfkit` command line (`dnfkit clean`, `dnfkit report`, `dnfkit
p300-benchmark --report`, `dnfkit robot --plot`: their own PLplot figures are
copied as they are) or by the Python package of the same build, the plots of
the traces and spectra with matplotlib (Debian's python3-matplotlib). The
data are the public recordings in ../shared/datasets (see its README);
without them the script says so and exits 77 (ctest's SKIP_RETURN_CODE).

Images that other programs make (listed in PRODUCED_ELSEWHERE below) are
written only when asked (tests/docs/check_docs.py checks that they are committed):
    web-view.png: a browser screenshot of dnfkitd's live web view, taken by
                  the web-view browser test (tests/daemon/web_view.py, which
                  also leaves it in the build folder); written here with
                  --dnfkitd build/daemon/dnfkitd (about 40 s more).
    web-view-montage.png: the same test's montage of six channels.

Runs in about 15 s on two cores. The output folder is created; its images
are replaced.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

# Linked from the docs but produced by another program (name: what makes it).
PRODUCED_ELSEWHERE = {
    "web-view.png": "tests/daemon/web_view.py (the web-view browser test; make_figures.py --dnfkitd)",
    "web-view-montage.png": "tests/daemon/web_view.py (the same test, its six-channel montage)",
}

# Every image this script writes, and where it is linked (checked by tests/docs/check_docs.py).
FIGURES = [
    "clean-ecg-emg.png",      # README.md: raw against cleaned, spectra, the do-no-harm guard
    "eeg-emg-truth.png",      # docs/cleaning.md: EEG with real EMG added, against the truth
    "guard-quiet-eeg.png",    # docs/cleaning.md: a quiet recording left as it is
    "report-zoom.png",        # docs/analysis.md: `dnfkit report`'s zoom on the loudest burst
    "report-psd.png",         # docs/analysis.md: `dnfkit report`'s PSDs
    "p300-benchmark.png",     # docs/analysis.md: `dnfkit p300-benchmark --report`'s averages
    "p300-benchmark-snr.png", # docs/analysis.md: its SNR figure
    "robot-trajectory.png",   # docs/closed-loop.md: `dnfkit robot --plot`
    "robot-error.png",        # docs/closed-loop.md
]

SKIP = 77
FS = 250.0
DPI = 80


def run(cmd: list[str], **kw) -> str:
    done = subprocess.run(cmd, check=False, capture_output=True, text=True, **kw)
    if done.returncode != 0:
        sys.exit(f"make_figures: {' '.join(cmd)} failed ({done.returncode}):\n{done.stdout}{done.stderr}")
    return done.stdout + done.stderr


def chain_named(dnfkit, path):
    """A table `dnfkit clean` wrote, {chain's column name: samples} (the file names them by the signal)."""
    rec = dnfkit.read_recording(str(path))
    return {column: rec["data"][i] for column, i in dnfkit.chain_columns(rec["labels"]).items()}


def microvolts(x):
    return 1e6 * x


def psd(dnfkit, x):
    f, p = dnfkit.welch(x, fs=FS, nperseg=int(FS))
    return f, p


def loudest_window(np, reference, start, seconds):
    """Start (samples) of the window of `seconds` after `start` where the reference is loudest."""
    n = int(seconds * FS)
    power = np.convolve(reference[start:] ** 2, np.ones(n), mode="valid")
    return start + int(np.argmax(power))


def guard_share(np, applied, unguarded, step):
    """The share of the remover the guard applied, per window of `step` samples:
    the least-squares gain of the applied remover on the unguarded one (the net
    learns the same with the guard on or off, so the two differ by that share only)."""
    times, shares = [], []
    for i in range(0, len(applied) - step + 1, step):
        y = unguarded[i:i + step]
        energy = float(np.dot(y, y))
        times.append((i + step / 2) / FS)
        shares.append(float(np.dot(applied[i:i + step], y)) / energy if energy > 0 else 0.0)
    return np.array(times), np.array(shares)


def figure_clean_ecg_emg(ctx, out: Path):
    """README's figure: a recording with real muscle noise, raw against cleaned."""
    np, plt, dnfkit = ctx["np"], ctx["plt"], ctx["dnfkit"]
    src = ctx["datasets"] / "ecg-emg" / "recording1.tsv"
    tmp = ctx["tmp"]
    # The command line's own numbers: the default chain, then the same chain with the guard watching only.
    cleaned, watched = tmp / "ecg1.tsv", tmp / "ecg1-watch.tsv"
    summary = run([ctx["tool"], "clean", str(src), "-o", str(cleaned), "--fs", "250", "--baselines", "none", "-q"])
    cfg = tmp / "watch.toml"
    cfg.write_text("[guard]\nenabled = false\n")
    run([ctx["tool"], "clean", str(src), "-o", str(watched), "--fs", "250", "--baselines", "none", "-q",
         "--config", str(cfg)])
    d, w = chain_named(dnfkit, cleaned), chain_named(dnfkit, watched)
    d_in = dnfkit.read_recording(str(src))["data"]
    t, raw, out_dnf = d["time"], d["signal"], d["dnf"]
    warm = int(60 * FS)
    a = loudest_window(np, d["reference"], warm, 4.0)
    sl = slice(a, a + int(4 * FS))
    times, shares = guard_share(np, d["remover"], w["remover"], int(FS))

    fig = plt.figure(figsize=(10, 6.6))
    grid = fig.add_gridspec(2, 2, height_ratios=[1.2, 1], hspace=0.45, wspace=0.25)
    ax = fig.add_subplot(grid[0, :])
    ax.plot(t[sl], microvolts(raw[sl]), color="0.6", lw=0.8, label="recorded (ECG + muscle noise)")
    ax.plot(t[sl], microvolts(out_dnf[sl]), color="C0", lw=1.0, label="cleaned by dnfkit clean (DNF)")
    ax.set_xlabel("time / s")
    ax.set_ylabel("uV")
    ax.set_title("ecg-emg/recording1.tsv: the 4 s with the most muscle noise (after 60 s)")
    ax.legend(loc="upper right", fontsize=9)
    ax = fig.add_subplot(grid[1, 0])
    f, p_raw = psd(dnfkit, raw[warm:])
    _, p_out = psd(dnfkit, out_dnf[warm:])
    ax.semilogy(f, p_raw, color="0.6", label="recorded")
    ax.semilogy(f, p_out, color="C0", label="cleaned")
    ax.set_xlabel("frequency / Hz")
    ax.set_ylabel("V^2/Hz")
    ax.set_title("Welch PSD, 60 s to the end")
    ax.legend(fontsize=9)
    ax = fig.add_subplot(grid[1, 1])
    ax.plot(times, 100 * shares, color="C2")
    ax.set_ylim(-5, 105)
    ax.set_xlabel("time / s")
    ax.set_ylabel("% of the remover applied")
    ax.set_title("do-no-harm guard (1 s windows)")
    # The run's reading, as `dnfkit clean`'s summary gives it (the Python package computes the same chain).
    g = dnfkit.clean(d_in[1], d_in[2], FS, lms=False, nlms=False, laplace=False).guard
    verdict = "warning: signal loss" if g["warning"] else "no sign of signal loss"
    ax.text(0.02, 0.96, f"whole run: {100 * g['applied']:.0f} % applied on average,\n"
            f"signal-band SNR {g['signal_band_snr']}, {verdict}",
            transform=ax.transAxes, va="top", fontsize=8, bbox=dict(facecolor="white", alpha=0.8, lw=0))
    fig.savefig(out, dpi=DPI)
    plt.close(fig)
    return summary[summary.find("Do-no-harm"):summary.find(" wall time")].rsplit(". ", 1)[0]


def figure_eeg_emg_truth(ctx, out: Path):
    """EEG recorded at the ring electrode with real EMG added, cleaned, against the recording (the truth)."""
    np, plt, dnfkit = ctx["np"], ctx["plt"], ctx["dnfkit"]
    folder = ctx["tmp"] / "eeg-emg"
    run([ctx["tool"], "sim", "--eeg-emg", str(folder), "--datasets", str(ctx["datasets"]), "--seed", "1"])
    src = folder / "subject1-eyes-open.tsv"
    m = np.genfromtxt(src, names=True)
    result = dnfkit.clean(m["inner"], m["outer"], FS, lms=False, nlms=False, laplace=False)
    truth = dnfkit.clean(m["clean"], m["outer"], FS, lms=False, nlms=False, laplace=False)["signal"]
    t, noisy, out_dnf = result["time"], result["signal"], result["dnf"]
    warm = int(60 * FS)
    a = loudest_window(np, result["reference"], warm, 3.0)
    sl = slice(a, a + int(3 * FS))
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 3.6), gridspec_kw={"width_ratios": [1.6, 1]})
    ax.plot(t[sl], microvolts(noisy[sl]), color="0.65", lw=0.8, label="EEG + real EMG (input)")
    ax.plot(t[sl], microvolts(truth[sl]), color="k", lw=1.0, label="EEG as recorded (truth)")
    ax.plot(t[sl], microvolts(out_dnf[sl]), color="C0", lw=1.0, ls="--", label="cleaned (DNF)")
    ax.set_xlabel("time / s")
    ax.set_ylabel("uV")
    ax.set_title("ring-eeg subject 1 with EMG added (dnfkit sim --eeg-emg)")
    ax.legend(fontsize=8, loc="upper right")
    for x, label, style in ((noisy, "input", dict(color="0.65")), (truth, "truth", dict(color="k")),
                            (out_dnf, "cleaned", dict(color="C0", ls="--"))):
        f, p = psd(dnfkit, x[warm:])
        bx.semilogy(f, p, label=label, **style)
    bx.set_xlabel("frequency / Hz")
    bx.set_ylabel("V^2/Hz")
    bx.set_title("Welch PSD after 60 s")
    bx.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=DPI)
    plt.close(fig)
    return result.guard["summary"] if result.guard else ""


def figure_guard_quiet(ctx, out: Path):
    """A recording with little muscle noise: the guard applies none of the remover."""
    np, plt, dnfkit = ctx["np"], ctx["plt"], ctx["dnfkit"]
    rec = dnfkit.read_recording(str(ctx["datasets"] / "ring-eeg" / "subject1-eyes-open.tsv"))
    data = rec["data"]
    guarded = dnfkit.clean(data[1], data[2], FS, lms=False, nlms=False, laplace=False)
    watched = dnfkit.clean(data[1], data[2], FS, lms=False, nlms=False, laplace=False, **{"guard.enabled": False})
    t = guarded["time"]
    warm = int(60 * FS)
    sl = slice(warm, warm + int(4 * FS))
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 3.6), gridspec_kw={"width_ratios": [1.6, 1]})
    ax.plot(t[sl], microvolts(guarded["signal"][sl]), color="0.6", lw=1.6, label="recorded")
    ax.plot(t[sl], microvolts(watched["dnf"][sl]), color="C3", lw=0.8, label="DNF without the guard")
    ax.plot(t[sl], microvolts(guarded["dnf"][sl]), color="C0", lw=0.8, ls="--", label="DNF with the guard (default)")
    ax.set_xlabel("time / s")
    ax.set_ylabel("uV")
    ax.set_title("ring-eeg/subject1-eyes-open.tsv (little muscle noise)")
    ax.legend(fontsize=8, loc="upper right")
    for x, label, style in ((guarded["signal"], "recorded", dict(color="0.6", lw=2)),
                            (watched["dnf"], "without the guard", dict(color="C3")),
                            (guarded["dnf"], "with the guard", dict(color="C0", ls="--"))):
        f, p = psd(dnfkit, x[warm:])
        bx.semilogy(f, p, label=label, **style)
    g = guarded.guard
    bx.set_title(f"guard: SNR {g['signal_band_snr']}, {100 * g['applied']:.0f} % applied", fontsize=10)
    bx.set_xlabel("frequency / Hz")
    bx.set_ylabel("V^2/Hz")
    bx.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=DPI)
    plt.close(fig)
    return g["summary"]


def figures_report(ctx, out_dir: Path):
    """`dnfkit report` of the cleaned recording of the README's figure, and the P300 benchmark's report."""
    tmp = ctx["tmp"]
    cleaned = tmp / "report-in" / "recording1.tsv"
    cleaned.parent.mkdir()
    src = ctx["datasets"] / "ecg-emg" / "recording1.tsv"
    run([ctx["tool"], "clean", str(src), "-o", str(cleaned), "--fs", "250", "-q",
         "--weight-distances", str(cleaned.with_suffix(".weights.tsv"))])
    report = tmp / "report"
    run([ctx["tool"], "report", str(report), "--from", str(cleaned)])
    shutil.copyfile(report / "r1-zoom.png", out_dir / "report-zoom.png")
    shutil.copyfile(report / "r1-psd.png", out_dir / "report-psd.png")
    bench = tmp / "p300"
    run([ctx["tool"], "p300-benchmark", "--datasets", str(ctx["datasets"]), "--report", str(bench)])
    shutil.copyfile(bench / "r1-p300.png", out_dir / "p300-benchmark.png")
    shutil.copyfile(bench / "snr.png", out_dir / "p300-benchmark-snr.png")


def figures_robot(ctx, out_dir: Path):
    plots = ctx["tmp"] / "robot"
    run([ctx["tool"], "robot", "--learner", "cldl", "--seed", "1", "--steps", "3000", "--plot", str(plots)])
    shutil.copyfile(plots / "trajectory.png", out_dir / "robot-trajectory.png")
    shutil.copyfile(plots / "error.png", out_dir / "robot-error.png")


def main() -> int:
    here = Path(__file__).resolve().parent
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--tool", default=str(here.parent / "build" / "tools" / "dnfkit"), help="the dnfkit binary")
    p.add_argument("--python", default=str(here.parent / "build" / "python"),
                   help="folder holding the dnfkit Python package (build/python)")
    p.add_argument("--datasets", default=str(here.parent.parent / "shared" / "datasets"),
                   help="the shared recordings (default ../shared/datasets)")
    p.add_argument("--out", default=str(here / "images"), help="output folder (default docs/images)")
    p.add_argument("--dnfkitd", help="the dnfkitd binary: also take web-view.png with the browser test")
    p.add_argument("--list", action="store_true", help="print the images this script writes and exit")
    args = p.parse_args()
    if args.list:
        print("\n".join(FIGURES))
        return 0
    datasets = Path(args.datasets)
    if not (datasets / "ecg-emg").is_dir() or not (datasets / "ring-eeg").is_dir():
        print(f"SKIP: {datasets} has no ecg-emg/ and ring-eeg/ (the shared recordings); no figure written")
        return SKIP
    if not os.access(args.tool, os.X_OK):
        sys.exit(f"make_figures: {args.tool} is not an executable dnfkit (give --tool)")
    sys.path.insert(0, args.python)
    os.environ.setdefault("MPLBACKEND", "Agg")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    try:
        import dnfkit
    except ImportError as e:
        sys.exit(f"make_figures: the dnfkit Python package is not in {args.python} ({e}); give --python")
    plt.rcParams.update({"font.size": 10, "axes.grid": True, "grid.alpha": 0.3})

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="dnfkit-figures-") as tmp:
        ctx = dict(np=np, plt=plt, dnfkit=dnfkit, tool=args.tool, datasets=datasets, tmp=Path(tmp))
        print("clean-ecg-emg.png:", figure_clean_ecg_emg(ctx, out / "clean-ecg-emg.png"))
        print("eeg-emg-truth.png:", figure_eeg_emg_truth(ctx, out / "eeg-emg-truth.png"))
        print("guard-quiet-eeg.png:", figure_guard_quiet(ctx, out / "guard-quiet-eeg.png"))
        figures_report(ctx, out)
        figures_robot(ctx, out)
    if args.dnfkitd:
        done = subprocess.run([sys.executable, str(here.parent / "tests" / "daemon" / "web_view.py"), args.dnfkitd,
                               str(datasets), str(out / "web-view.png")], capture_output=True, text=True)
        if done.returncode != 0:
            sys.exit(f"make_figures: the web-view browser test failed:\n{done.stdout[-3000:]}")
        print("web-view.png: the live view of a replayed ring-eeg recording, in chromium; "
              "web-view-montage.png: its six-channel montage")
    missing = [f for f in FIGURES if not (out / f).is_file() or (out / f).stat().st_size == 0]
    if missing:
        sys.exit(f"make_figures: not written: {', '.join(missing)}")
    print(f"wrote {len(FIGURES)} images to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
