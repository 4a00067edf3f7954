#!/usr/bin/env bash
# End-to-end checks of `dnfkit clean` and `dnfkit sim` as a user runs them.
# usage: clean_cli.sh DNFKIT SHARED_DATASETS [PYTHON [REQUIRE_MNE]]
# PYTHON: a python3 with MNE for the EDF check; REQUIRE_MNE=1 makes its
# absence a failure (CI), otherwise the check is skipped, saying so.
set -u
dnfkit=$1 datasets=$2 python=${3:-} require_mne=${4:-0}
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
pass() { echo "ok: $*"; }
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

cd "$work"
"$dnfkit" sim -o sim.tsv --seconds 30 --seed 4 >/dev/null || fail "sim"
out=$("$dnfkit" clean sim.tsv -o clean.tsv --fs 250 2>&1) && pass "clean runs" || fail "clean: $out"
# Issue 35: the columns by the input's labels (sim.tsv's inner and outer).
[ "$(head -1 clean.tsv)" = "$(printf 'time\tinner\tinner_dnf\tinner_remover\tinner_lms\tinner_nlms\tinner_laplace\ttrigger\touter')" ] \
  && pass "header row" || fail "header row: $(head -1 clean.tsv)"
[ "$(wc -l < clean.tsv)" -eq 7501 ] && pass "one row per sample" || fail "rows: $(wc -l < clean.tsv)"
grep -q "samples/s" <<<"$out" && grep -q "Divergence events 0" <<<"$out" && pass "summary" || fail "summary: $out"

out=$("$dnfkit" clean sim.tsv -o float.tsv --fs 250 --float 2>&1) && grep -q "after the DNF" <<<"$out" \
  && pass "float net" || fail "float net: $out"

# Bad input: message names file, line, column and text; non-zero exit; no output.
{ head -100 sim.tsv; printf '100\t1e-5\tabc\t0\t0\t0\n'; tail -n +102 sim.tsv; } > bad.tsv
if out=$("$dnfkit" clean bad.tsv -o badout.tsv --fs 250 2>&1); then fail "bad input accepted"; else
  grep -q "bad.tsv:101: column 3: 'abc'" <<<"$out" && pass "bad input message" || fail "message: $out"
fi
[ ! -e badout.tsv ] && [ -z "$(ls -A | grep '\.tmp-')" ] && pass "nothing left behind" || fail "left: $(ls -A)"
"$dnfkit" clean sim.tsv -o x.tsv >/dev/null 2>&1 && fail "text without --fs accepted" || pass "text needs --fs"
"$dnfkit" clean sim.tsv -o x.tsv --fs 250 --signal-column 9 >/dev/null 2>&1 && fail "missing column accepted" || pass "missing column rejected"
printf '[dnf]\ntaps = 20\nbogus = 1\n' > bad.toml
out=$("$dnfkit" clean sim.tsv -o x.tsv --fs 250 --config bad.toml 2>&1) && fail "bad config accepted" \
  || { grep -q "bad.toml:3: dnf.bogus: unknown key" <<<"$out" && pass "config key named" || fail "config: $out"; }
printf '[dnf]\ntaps = 20\nlearning_rate = 0.02\n[input]\nfs = 250.0\n' > good.toml
out=$("$dnfkit" clean sim.tsv -o cfg.tsv --config good.toml 2>&1) && grep -q "20 taps" <<<"$out" \
  && pass "config file" || fail "config file: $out"

# Many files: one bad file fails alone, the others are written, exit non-zero.
mkdir outdir
"$dnfkit" sim -o sim2.tsv --seconds 20 --seed 5 >/dev/null
if out=$("$dnfkit" clean sim.tsv bad.tsv sim2.tsv -O outdir --fs 250 -j 2 2>&1); then fail "batch with a bad file exited 0"; else
  [ -s outdir/sim.tsv ] && [ -s outdir/sim2.tsv ] && [ ! -e outdir/bad.tsv ] && grep -q "1 of 3 files failed" <<<"$out" \
    && pass "batch reports failures" || fail "batch: $out $(ls outdir)"
fi

mkdir other && cp sim2.tsv other/sim.tsv
"$dnfkit" clean sim.tsv other/sim.tsv -O outdir --fs 250 >/dev/null 2>&1 && fail "same-named inputs accepted" \
  || pass "same-named inputs rejected"
"$dnfkit" clean sim.tsv sim2.tsv -O outdir --fs 250 --format edf -j 2 >/dev/null 2>&1 && [ -s outdir/sim.edf ] && [ -s outdir/sim2.edf ] \
  && pass "parallel EDF output" || fail "parallel EDF output"

# EDF output readable by MNE, with the triggers as annotations.
"$dnfkit" clean sim.tsv -o clean.edf --fs 250 >/dev/null 2>&1 || fail "EDF output"
"$dnfkit" clean clean.edf -o again.tsv --signal-column 2 --reference-column 1 >/dev/null 2>&1 && pass "EDF input" || fail "EDF input"
if [ -n "$python" ] && "$python" -c "import mne" 2>/dev/null; then
  "$python" - <<'PY' && pass "MNE reads the EDF" || fail "MNE cannot read the EDF"
import mne
raw = mne.io.read_raw_edf("clean.edf", preload=True, verbose="ERROR")
assert raw.info["sfreq"] == 250.0, raw.info["sfreq"]
assert raw.ch_names[:2] == ["inner", "inner_dnf"], raw.ch_names
assert len(raw.annotations) > 0
# The trigger column's rising edges under its label; a count, not microvolts.
assert set(raw.annotations.description) == {"trigger"}, set(raw.annotations.description)
assert raw._orig_units["trigger"] != "µV" and raw._orig_units["inner_dnf"] == "µV", raw._orig_units
PY
  # Issue 35 item 3: an EDF+ written per the specification (not by EDFlib), its labels, start, units and
  # named events kept through clean (the events at the rows the delayed
  # outputs carry them), and the analyses read the output as it is.
  PYTHONPATH="$here" "$python" - <<'PY' || fail "EDF+ not written"
import datetime, numpy as np
from edf_plus import write_edf_plus
fs, n = 250, 250 * 30
rng = np.random.default_rng(3)
ring = rng.standard_normal(n) * 20
cz = rng.standard_normal(n) * 5 + 0.8 * ring
onsets = np.arange(8.0, 28.0, 1.5)
events = [(t, "P300" if i % 2 else "std") for i, t in enumerate(onsets)]
write_edf_plus("mne.edf", ["Cz", "Ring"], ["uV", "uV"], np.vstack([cz, ring]), fs,
               datetime.datetime(2024, 3, 5, 10, 20, 30), events)
PY
  "$dnfkit" clean mne.edf -o mne-clean.edf --signal-column Cz --reference-column Ring --baselines lms,laplace >/dev/null 2>&1 \
    || fail "clean MNE's EDF"
  "$python" - <<'PY' && pass "labels, units, start and event names kept" || fail "identity lost"
import mne, numpy as np
src = mne.io.read_raw_edf("mne.edf", verbose="ERROR")
out = mne.io.read_raw_edf("mne-clean.edf", verbose="ERROR")
assert out.ch_names == ["Cz", "Cz_dnf", "Cz_remover", "Cz_lms", "Cz_laplace", "trigger", "Ring"], out.ch_names
assert out.info["meas_date"] == src.info["meas_date"], (out.info["meas_date"], src.info["meas_date"])
assert list(out.annotations.description) == list(src.annotations.description), out.annotations.description
# The outputs lag the input by the chain's delay (25 samples at 250 Hz).
lag = out.annotations.onset - src.annotations.onset
assert np.allclose(lag, 25 / 250, atol=1e-3), lag
PY
  # Issue 38 item 3: channel types, kept as EDF+ keeps them (the label's type
  # prefix, which MNE's infer_types reads; the trigger by its name), and units.
  PYTHONPATH="$here" "$python" - <<'PY' || fail "typed EDF+ not written"
import datetime, numpy as np
from edf_plus import write_edf_plus
fs, n = 250, 250 * 20
rng = np.random.default_rng(4)
ring = rng.standard_normal(n) * 20
cz = rng.standard_normal(n) * 5 + 0.8 * ring
write_edf_plus("typed.edf", ["EEG Cz", "EMG Ring", "ECG"], ["uV", "uV", "mV"],
               np.vstack([cz, ring, rng.standard_normal(n)]), fs, datetime.datetime(2024, 3, 5, 10, 20, 30), [])
PY
  "$dnfkit" clean typed.edf -o typed-clean.bdf --signal-column "EEG Cz" --reference-column "EMG Ring" --baselines lms \
    >/dev/null 2>&1 || fail "clean a typed EDF+"
  "$python" - <<'PY' && pass "channel types and units kept" || fail "channel types lost"
import mne
out = mne.io.read_raw_bdf("typed-clean.bdf", infer_types=True, verbose="ERROR")
types = dict(zip(out.ch_names, out.get_channel_types()))
assert types == {"Cz": "eeg", "Cz_dnf": "eeg", "Cz_remover": "eeg", "Cz_lms": "eeg", "trigger": "stim",
                 "Ring": "emg"}, types
assert out._orig_units["Cz_dnf"] == "µV" and out._orig_units["Ring"] == "µV", out._orig_units
plain = mne.io.read_raw_bdf("typed-clean.bdf", verbose="ERROR")
assert plain.get_channel_types(picks=["trigger"]) == ["stim"], "the trigger is MNE's stim channel without options"
PY
  for cmd in "report mne-report --from mne-clean.edf" "snr mne-clean.edf --columns signal dnf lms" \
             "psd mne-clean.edf --column Cz_dnf" "p300 mne-clean.edf --column dnf"; do
    out=$("$dnfkit" $cmd 2>&1) >/dev/null && pass "$cmd" || fail "$cmd: $out"
  done
elif [ "$require_mne" = 1 ]; then
  fail "MNE check required, but '${python:-no python}' cannot import mne"
else
  echo "skip: '${python:-no python}' cannot import mne, the EDF is not checked with MNE"
fi

# Issue 24: a text table with --fs is cleaned block by block as it is read
# (32768 rows a block); one whose rate its time column gives is read whole.
# The same table both ways (times at 1/512 s are exact, so the column gives
# 512 Hz exactly): every output byte for byte, the chain, the weight
# distances and the EDF (its start time aside: bytes 169-184) alike, over
# three blocks with a trigger in each.
"$dnfkit" sim -o long.tsv --seconds 140 --fs 512 --seed 6 >/dev/null \
  && "$dnfkit" clean long.tsv -o timed.tsv --fs 512 --baselines none --taps 20 -q >/dev/null || fail "long recording"
for mode in streamed whole; do
  rate=(); [ $mode = streamed ] && rate=(--fs 512)
  "$dnfkit" clean timed.tsv "${rate[@]}" -o $mode.tsv --signal-column 2 --reference-column 6 --trigger-column 5 \
    --save-chain $mode.toml --weight-distances $mode.distances.tsv -q >/dev/null 2>&1 \
    && "$dnfkit" clean timed.tsv "${rate[@]}" -o $mode.edf --signal-column 2 --reference-column 6 --trigger-column 5 \
      -q >/dev/null 2>&1 || fail "clean $mode"
done
if [ "$(wc -l < whole.tsv)" -eq 71681 ] && cmp -s streamed.tsv whole.tsv && cmp -s streamed.toml whole.toml \
  && cmp -s streamed.distances.tsv whole.distances.tsv && cmp -s <(head -c 168 streamed.edf) <(head -c 168 whole.edf) \
  && cmp -s -i 184 streamed.edf whole.edf; then
  pass "a table cleaned block by block as it is read equals it read whole"
else
  fail "block by block differs: $(cmp streamed.tsv whole.tsv; cmp streamed.toml whole.toml; cmp -i 184 streamed.edf whole.edf)"
fi
{ head -40000 timed.tsv; printf '39999\t1\tx\t0\t0\t0\n'; tail -n +40002 timed.tsv; } > late.tsv
if out=$("$dnfkit" clean late.tsv --fs 512 -o late-out.tsv --signal-column 2 --reference-column 6 2>&1); then
  fail "a bad row in the second block accepted"
else
  grep -q "late.tsv:40001: column 3: 'x'" <<<"$out" && [ ! -e late-out.tsv ] && [ -z "$(ls -A | grep '\.tmp-')" ] \
    && pass "a bad row in a later block: named, nothing written" || fail "later block: $out $(ls -A)"
fi

# A Glasgow-layout participant folder, cleaned with that layout's columns.
"$dnfkit" sim --glasgow participant --seconds 20 --seed 6 >/dev/null || fail "sim --glasgow"
"$dnfkit" clean participant/rawp300.tsv -o p300.tsv --fs 250 --signal-column 1 --reference-column 2 --trigger-column 3 \
  >/dev/null 2>&1 && "$dnfkit" clean participant/jawclench.tsv -o jaw.tsv --fs 500 --signal-column 8 \
  --reference-column 9 --trigger-column 0 >/dev/null 2>&1 && [ "$(wc -l < jaw.tsv)" -eq 10001 ] \
  && pass "Glasgow layout" || fail "Glasgow layout"

# The CR-only real recordings.
if [ -d "$datasets/ring-eeg-short-cr" ]; then
  "$dnfkit" clean "$datasets/ring-eeg-short-cr/subject1.tsv" -o cr.tsv --fs 250 >/dev/null 2>&1 \
    && [ "$(wc -l < cr.tsv)" -gt 7000 ] && pass "CR-only recording" || fail "CR-only recording"
else
  echo "skip: $datasets not found, CR-only recording not checked"
fi

out=$("$dnfkit" sim --eeg-emg none --datasets "$work/missing" 2>&1) && fail "missing data sets accepted" \
  || { grep -q "$work/missing not found" <<<"$out" && [ ! -e none ] && pass "missing data sets named" || fail "missing data sets: $out"; }
out=$("$dnfkit" sim -o x.tsv --mix-snr 3 2>&1) && fail "--mix-snr without --eeg-emg accepted" \
  || { grep -q -- "--mix-snr requires --eeg-emg" <<<"$out" && pass "--mix-snr needs --eeg-emg" || fail "--mix-snr: $out"; }

# The semi-synthetic EEG with real EMG, written out with its truth: the
# columns follow the mix of datasets/eeg_emg.hpp back to the recording.
# The checks need only the standard library: any python3 will do.
checker=$python; [ -x "$checker" ] || checker=$(command -v python3 || true)
if [ -z "$checker" ]; then
  echo "skip: no python3, the EEG with real EMG export not checked"
elif [ -d "$datasets/ring-eeg" ] && [ -d "$datasets/ecg-emg" ]; then
  if out=$("$dnfkit" sim --eeg-emg mixes --datasets "$datasets" 2>&1) && [ "$(ls mixes | wc -l)" -eq "$(ls "$datasets/ring-eeg" | wc -l)" ]; then
    "$checker" - "$datasets/ring-eeg/subject1-eyes-closed.tsv" mixes/subject1-eyes-closed.tsv <<'PY' \
      && pass "EEG with real EMG written with its truth" || fail "EEG with real EMG columns"
import sys
raw = [[float(v) for v in line.split()] for line in open(sys.argv[1])]
rows = open(sys.argv[2]).read().splitlines()
assert rows[0].split("\t") == ["sample", "inner", "outer", "clean", "noise", "ring_noise"], rows[0]
mix = [[float(v) for v in line.split("\t")] for line in rows[1:]]
assert len(mix) == len(raw), (len(mix), len(raw))
mean_inner = sum(r[1] for r in raw) / len(raw)
for r, m in zip(raw, mix):
    tol = 1e-9 * (1 + abs(m[1]) + abs(m[2]))  # the mix's own rounding; the text round-trips
    assert m[3] == r[1], (m, r)                                  # truth = the recording
    assert abs(m[1] - m[3] - m[4]) <= tol, m                     # inner = truth + noise
    assert abs(m[2] - r[2] - m[5] - 0.15 * (r[1] - mean_inner)) <= tol, m  # ring + its noise + 15 % leak
assert max(abs(m[4]) for m in mix) > 0 and max(abs(m[5]) for m in mix) > 0
PY
    # The level scales the added noise alone: 10 dB less SNR, sqrt(10) times the noise.
    "$dnfkit" sim --eeg-emg louder --datasets "$datasets" --mix-snr -10 >/dev/null 2>&1 \
      && "$checker" - mixes/subject2-eyes-open.tsv louder/subject2-eyes-open.tsv <<'PY' \
      && pass "sim --eeg-emg --mix-snr" || fail "sim --eeg-emg --mix-snr"
import sys
a, b = ([[float(v) for v in line.split("\t")] for line in open(f).read().splitlines()[1:]] for f in sys.argv[1:])
assert len(a) == len(b)
for x, y in zip(a, b):
    assert x[3] == y[3]
    for k in (4, 5):
        assert abs(y[k] - 10 ** 0.5 * x[k]) <= 1e-9 * (1 + abs(y[k])), (k, x, y)
PY
  else
    fail "sim --eeg-emg: $out"
  fi
else
  echo "skip: $datasets/ring-eeg or ecg-emg not found, the EEG with real EMG export not checked"
fi

# Issue 23: the benchmark families, written and scored, and the guard's summary.
out=$("$dnfkit" clean sim.tsv -o guarded.tsv --fs 250 2>&1)
grep -q "Do-no-harm guard: signal-band SNR" <<<"$out" && ! grep -q "WARNING" <<<"$out" \
  && pass "the guard's summary, no warning on the simulation" || fail "guard summary: $out"
if out=$("$dnfkit" sim --family sim-type fam 2>&1) && [ "$(ls fam | wc -l)" -eq 8 ] \
  && [ "$(head -1 fam/tuning-tonic-seed_1.tsv)" = "$(printf 'sample\tinner\touter\tclean\tnoise')" ]; then
  pass "sim --family writes every case with its truth"
else
  fail "sim --family: $out $(ls fam 2>&1)"
fi
out=$("$dnfkit" quality --families sim-type --part tuning --seconds 30 --cases cases.tsv 2>&1)
if grep -q "targets (issues 23 and 34)" <<<"$out" && grep -q "the do-no-harm monitor against the truth" <<<"$out" \
  && grep -q "every member at least max(0, its best linear) - 1 dB" <<<"$out" && grep -q "no octave band of the DNF above" <<<"$out" \
  && grep -q "Wiener and net share, layer distances" <<<"$out" \
  && [ "$(tail -n +2 cases.tsv | wc -l)" -eq 4 ] && ! grep -q $'\treport\t' cases.tsv; then
  pass "quality --families scores one family's tuning part"
else
  fail "quality --families: $out"
fi
# The truth-aware linear ceiling of each member: on sim-type's linear path
# with the signal leaking into the reference, the filter fitted with the
# truth must beat every power-minimising linear baseline (they cancel some of
# the signal through the leak; sim-type: about +20 dB against +14).
ceiling_check=$(awk -F'\t' 'NR == 1 { for (i = 1; i <= NF; ++i) col[$i] = i; next }
  { best = $col["LMS_change_db"]; if ($col["NLMS_change_db"] > best) best = $col["NLMS_change_db"]
    if ($col["regression_change_db"] > best) best = $col["regression_change_db"]
    c = $col["linear_ceiling_change_db"]; if (!(c + 0 > best + 1)) print "member " NR - 1 ": ceiling " c " best linear " best }' cases.tsv)
if [ -z "$ceiling_check" ] && head -1 cases.tsv | grep -q $'\tlinear_ceiling_change_db$'; then
  pass "quality --families: the truth-aware linear ceiling lies above every linear baseline on a linear path"
else
  fail "linear ceiling: $ceiling_check $(head -1 cases.tsv)"
fi
out=$("$dnfkit" quality --part tuning 2>&1) && fail "--part without --families accepted" \
  || { grep -q -- "--part requires --families" <<<"$out" && pass "--part needs --families" || fail "--part: $out"; }
out=$("$dnfkit" quality --families sim-nothing 2>&1) && fail "an unknown family accepted" \
  || { grep -q "sim-nothing" <<<"$out" && pass "an unknown family is refused, named" || fail "unknown family: $out"; }

echo "$failures failure(s)"
[ "$failures" -eq 0 ]
