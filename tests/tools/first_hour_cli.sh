#!/usr/bin/env bash
# Issue 35's first hour with `dnfkit clean`, as a new user met it: each
# numbered part below is one thing met, checked as the command, the file
# and the message.
# usage: first_hour_cli.sh DNFKIT VERSION [DATASETS]
set -u
dnfkit=$1 version=$2 datasets=${3:-}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
pass() { echo "ok: $*"; }
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
# run ARGS...: the exit status into $rc, stdout into $out, stderr into $err.
run() {
  "$dnfkit" "$@" >out.txt 2>err.txt
  rc=$?
  out=$(cat out.txt) err=$(cat err.txt)
}
# Only printable ASCII, tabs and line ends: no byte of a binary file.
plain_text() { [ "$(LC_ALL=C tr -d '\11\12\15\40-\176' < "$1" | wc -c)" -eq 0 ]; }

cd "$work"
"$dnfkit" sim -o sim.tsv --seconds 10 >/dev/null || fail "sim"

# 1. A setting's own check as the flag is parsed: a message, exit 2.
for bad in "--taps 0|--taps: dnf.taps: expected a whole number >= 1, got 0" \
           "--layers 0|--layers: dnf.layers: expected a whole number >= 1, got 0" \
           "--activation relux|--activation: dnf.activation: expected one of" \
           "--prefilter-order 0|--prefilter-order: prefilter.order: expected a whole number >= 1, got 0"; do
  flag=${bad%%|*} message=${bad#*|}
  # shellcheck disable=SC2086
  run clean sim.tsv -o x.tsv --fs 250 -q $flag
  [ "$rc" -eq 2 ] && [[ $err == "dnfkit: error: $message"* ]] && ! grep -q "terminate called" err.txt \
    && pass "$flag: exit 2, '$message'" || fail "$flag: exit $rc: $err"
done
run clean sim.tsv -o x.tsv --fs 250 -q --warmup -1
[ "$rc" -eq 2 ] && grep -q -- "--warmup: -1: expected a whole number >= 0" err.txt \
  && pass "--warmup -1 refused, not read as 2^64 - 1" || fail "--warmup -1: exit $rc: $out $err"
run clean sim.tsv -o x.tsv --fs 250 -q --delay ""
[ "$rc" -eq 2 ] && grep -q -- "--delay: an empty value" err.txt \
  && pass "--delay '' refused, not read as 0" || fail "--delay '': exit $rc: $out $err"
run clean sim.tsv --fs 250 -q
[ "$rc" -eq 2 ] && grep -q "dnfkit: error: give exactly one of -o OUTPUT and -O OUTDIR" err.txt \
  && pass "no output: exit 2" || fail "no output: exit $rc: $err"
run clean sim.tsv -o x.tsv -O dir --fs 250
[ "$rc" -eq 2 ] && grep -q "dnfkit: error: give exactly one of -o OUTPUT and -O OUTDIR" err.txt \
  && pass "-o and -O: exit 2" || fail "-o and -O: exit $rc: $err"
{ head -50 sim.tsv; printf '49\t1e-5\tabc\t0\t0\t0\n'; tail -n +52 sim.tsv; } > bad.tsv
run clean bad.tsv -o x.tsv --fs 250 -q
[ "$rc" -eq 1 ] && grep -q "dnfkit: error: bad.tsv:51: column 3: 'abc' is not a number" err.txt \
  && pass "bad data stays exit 1" || fail "bad data: exit $rc: $err"

# 11. Channels by label (item 3): --signal-column / --reference-column take a
# channel's label as [[channel]] does, give what the numbers give, and the
# summary names the channels it cleaned.
"$dnfkit" sim --electrodes 3 --seconds 10 -o cap.edf >/dev/null
run clean cap.edf -o by-number.tsv -q --signal-column 3 --reference-column 4,6
by_number=$out
run clean cap.edf -o by-label.tsv -q --signal-column inner2 --reference-column outer2,outer3
[ "$rc" -eq 0 ] && cmp -s by-number.tsv by-label.tsv && grep -q "(signal inner2, references outer2, outer3)" <<<"$out" \
  && grep -q "(signal inner2, references outer2, outer3)" <<<"$by_number" \
  && pass "channels by label: the same output, named in the summary" || fail "channels by label: exit $rc: $out $err"
run clean cap.edf -o x.tsv -q --signal-column Cz
[ "$rc" -eq 1 ] && grep -q "cap.edf: --signal-column: no source channel 'Cz' (the source has inner1" <<<"$err" \
  && pass "an unknown label is named with the file's channels" || fail "unknown label: exit $rc: $err"

# 2. --version: the project's version.
run --version
[ "$rc" -eq 0 ] && [ "$out" = "dnfkit $version" ] && pass "--version: $out" || fail "--version: exit $rc: $out $err"

# 3. -O creates a missing folder (and its parents); a file there is refused.
run clean sim.tsv -O cleaned/today --fs 250 -q
[ "$rc" -eq 0 ] && [ -s cleaned/today/sim.tsv ] && pass "-O creates cleaned/today" || fail "-O missing folder: exit $rc: $err"
touch afile
run clean sim.tsv -O afile --fs 250 -q
[ "$rc" -eq 2 ] && grep -q -- "--output-dir: afile: exists and is not a folder" err.txt && [ -f afile ] && [ ! -s afile ] \
  && pass "-O on a file: exit 2, named" || fail "-O on a file: exit $rc: $err"

# 4. --mains: the docs' 50, 60 or 0 (and in a --config).
run clean sim.tsv -o x.tsv --fs 250 -q --mains 55
[ "$rc" -eq 2 ] && grep -q -- "--mains: 55 not in {0,50,60}" err.txt && pass "--mains 55 refused" || fail "--mains 55: exit $rc: $err"
ok=1
for hz in 0 50 60 60.0; do run clean sim.tsv -o x.tsv --fs 250 -q --mains $hz; [ "$rc" -eq 0 ] || ok=0; done
[ $ok = 1 ] && pass "--mains 0, 50, 60 accepted" || fail "--mains accepted values: $err"
printf '[dnf]\ntaps = 20\n[prefilter]\nmains = 55\n' > mains.toml
run clean sim.tsv -o x.tsv --fs 250 -q --config mains.toml
[ "$rc" -eq 2 ] && [ "$err" = "dnfkit: error: mains.toml:4: prefilter.mains: 55 must be 50, 60 or 0" ] \
  && pass "[prefilter] mains = 55 in a --config refused, exit 2" || fail "--config mains = 55: exit $rc: $err"
printf '[dnf]\ntaps = 0\n' > taps.toml
run clean sim.tsv -o x.tsv --fs 250 -q --config taps.toml
[ "$rc" -eq 2 ] && grep -q "dnfkit: error: taps.toml:2: dnf.taps: expected a whole number >= 1" err.txt \
  && pass "a bad --config value is bad usage: exit 2" || fail "--config taps = 0: exit $rc: $err"

# 5. Too short to score after the warm-up: said in words, never nan.
"$dnfkit" sim -o short.tsv --seconds 4 >/dev/null
for case in "short.tsv|" "sim.tsv|--warmup 999999"; do
  file=${case%%|*} extra=${case#*|}
  # shellcheck disable=SC2086
  run clean "$file" -o x.tsv --fs 250 -q $extra
  [ "$rc" -eq 0 ] && grep -q "Noise band not scored: the recording ends before the warm-up does (" out.txt \
    && ! grep -qiw nan out.txt && pass "$file $extra: not scored, in words" || fail "$file $extra: exit $rc: $out $err"
done
run clean sim.tsv -o x.tsv --fs 250 -q --warmup 999999
grep -q "before the warm-up does (4000.0 s)" out.txt && pass "the warm-up's length given" || fail "warm-up length: $out"
run clean sim.tsv -o x.tsv --fs 250 -q --warmup 2400
[ "$rc" -eq 0 ] && grep -q "Noise band not scored: less than 1 s of finite samples after the warm-up (9.6 s)" out.txt \
  && ! grep -qiw nan out.txt && pass "0.4 s after the warm-up: not scored" || fail "0.4 s after the warm-up: $out"

# 6. --fs against a table's time column (250 Hz): refused beyond 1 %, named.
"$dnfkit" clean sim.tsv -o c.tsv --fs 250 -q >/dev/null || fail "clean to c.tsv"
run clean c.tsv -o y.tsv --fs 500 --signal-column 2 --reference-column 9 -q
[ "$rc" -eq 1 ] && grep -q "dnfkit: error: c.tsv: --fs 500 contradicts its time column's 250 Hz" err.txt && [ ! -e y.tsv ] \
  && pass "--fs 500 on a 250 Hz time column refused" || fail "--fs 500: exit $rc: $err"
run psd c.tsv --fs 500 --column dnf -o p.tsv
[ "$rc" -eq 1 ] && grep -q "c.tsv: --fs 500 contradicts its time column's 250 Hz" err.txt \
  && pass "psd --fs 500 refused too (a table read whole)" || fail "psd --fs 500: exit $rc: $err"
ok=1
for rate in 250 251 248; do
  run clean c.tsv -o y.tsv --fs $rate --signal-column 2 --reference-column 9 -q; [ "$rc" -eq 0 ] || ok=0
done
[ $ok = 1 ] && pass "--fs within 1 % of the time column accepted" || fail "--fs within 1 %: $err"
# A time column far longer than one block read as it streams (32768 rows).
"$dnfkit" sim -o long.tsv --seconds 140 --fs 512 --seed 6 >/dev/null \
  && "$dnfkit" clean long.tsv -o timed.tsv --fs 512 --baselines none --taps 20 -q >/dev/null || fail "long recording"
run clean timed.tsv -o y.tsv --fs 256 --signal-column 2 --reference-column 6 --baselines none --taps 20 -q
[ "$rc" -eq 1 ] && grep -q "timed.tsv: --fs 256 contradicts its time column's 512 Hz" err.txt \
  && pass "a long table's time column against --fs" || fail "long table --fs 256: exit $rc: $err"

# 7. Binary files: named, their bytes not echoed; -o only what it writes.
printf '\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\0\x10\0\0\0\x10\x08\x06' > image.png
printf '\0\0\0\x64\0\0\0\x1f\0\0\0\x14\xff\xfe\n1 2 3\n' > raw.fif
printf 'a\tb\tc\n1\t2\t3\n4\t\xff\xfe\t6\n' > late.tsv
for case in "image.png|0" "raw.fif|0" "late.tsv|14"; do
  file=${case%%|*} byte=${case#*|}
  run clean "$file" -o x.tsv --fs 250 -q
  [ "$rc" -eq 1 ] && grep -q "dnfkit: error: $file: not a text table (binary data at byte $byte); dnfkit reads TSV/CSV, EDF/BDF, BrainVision (.vhdr), XDF, WAV/FLAC" err.txt \
    && plain_text err.txt && pass "$file: not a text table, at byte $byte" || fail "$file: exit $rc: $(cat -v err.txt)"
done
printf 'time\tCz \xc2\xb5V\tref\n0\t1\t2\n0.004\t1\tx\n' > labels.tsv
run clean labels.tsv -o x.tsv --fs 250 -q
[ "$rc" -eq 1 ] && grep -q "labels.tsv:3: column 3: 'x' is not a number" err.txt \
  && pass "a UTF-8 label is text" || fail "UTF-8 label: exit $rc: $err"
run clean sim.tsv -o x.xlsx --fs 250 -q
[ "$rc" -eq 2 ] && grep -q -- "--output: x.xlsx: '.xlsx' is not a format dnfkit writes; give .tsv, .edf, .bdf, .vhdr, .wav or .flac" err.txt \
  && [ ! -e x.xlsx ] && pass "-o x.xlsx refused, the formats named" || fail "-o x.xlsx: exit $rc: $err"
run clean sim.tsv -o X.EDF --fs 250 -q
[ "$rc" -eq 0 ] && [ -s X.EDF ] && pass "-o X.EDF (any case) written" || fail "-o X.EDF: exit $rc: $err"

# 8. The guard's capped readings in words, never as +-99 dB; a reference
# high-pass that leaves the guard no signal band to watch is refused.
"$dnfkit" sim -o sim30.tsv --seconds 30 >/dev/null || fail "sim 30 s"
run clean sim30.tsv -o x.tsv --fs 250 -q
[ "$rc" -eq 0 ] && grep -q "signal-band SNR below 40 Hz: noise everywhere: estimate capped (" out.txt && ! grep -q "99.0 dB" out.txt \
  && pass "a low capped SNR in words" || fail "low capped SNR: exit $rc: $out"
awk 'BEGIN { OFS = "\t" } NR > 1 { $3 = 0 } { print }' sim.tsv > quiet.tsv
run clean quiet.tsv -o x.tsv --fs 250 -q
[ "$rc" -eq 0 ] && grep -q "signal-band SNR below 40 Hz: no noise found yet (" out.txt && ! grep -q "99.0 dB" out.txt \
  && pass "a high capped SNR in words" || fail "high capped SNR: exit $rc: $out"
run clean sim.tsv -o narrow.tsv --fs 250 -q --reference-highpass 1
[ "$rc" -eq 2 ] && [ "$err" = "dnfkit: error: --reference-highpass: prefilter.reference_highpass = 1 Hz must be at least 4 x prefilter.signal_highpass = 0.5 Hz: the do-no-harm guard watches the signal band between them" ] \
  && [ ! -e narrow.tsv ] && pass "--reference-highpass 1 refused, both keys named" || fail "--reference-highpass 1: exit $rc: $out $err"
ok=1
for pair in "2|0.5" "40|10" "8|"; do
  ref=${pair%%|*} sig=${pair#*|}
  # shellcheck disable=SC2086
  run clean sim.tsv -o x.tsv --fs 250 -q --reference-highpass $ref ${sig:+--signal-highpass $sig}; [ "$rc" -eq 0 ] || ok=0
done
[ $ok = 1 ] && pass "reference high-passes of 4x the signal's and more accepted" || fail "4x accepted: $err"

# 9. The summary for scripts: --json (no prose), --summary F (and the
# prose), read with python3's json module; a batch ends "N of M files cleaned".
# json_check FILE PYTHON-EXPRESSION: the expression over the document d.
json_check() { python3 -c 'import json, sys; d = json.load(open(sys.argv[1])); sys.exit(0 if eval("(" + sys.argv[2] + ")") else 1)' "$1" "$2"; }
run clean sim30.tsv -o j.tsv --fs 250 -q --json
c='d["files"][0]["channels"][0]'
[ "$rc" -eq 0 ] && [ "${out:0:1}" = "{" ] && ! grep -q "Do-no-harm" <<<"$(head -1 out.txt)" \
  && json_check out.txt "d['cleaned'] == 1 and d['of'] == 1 and d['failures'] == [] and d['files'][0]['input'] == 'sim30.tsv'
    and d['files'][0]['wall_s'] > 0 and d['files'][0]['samples_per_s'] > 0
    and $c['output'] == 'j.tsv' and $c['label'] == 'inner' and $c['signal'] == 'inner' and $c['references'] == ['outer']
    and $c['samples'] == 7500 and $c['fs'] == 250 and $c['seconds'] == 30 and $c['taps'] == 50 and $c['layers'] == 3
    and $c['delay'] == 25 and $c['divergences'] == 0 and $c['nonfinite_samples'] == 0 and $c['bridged_gaps'] == []
    and $c['noise_band']['before'] > $c['noise_band']['after'] > 0 and $c['noise_band']['change_db'] < 0
    and $c['noise_band']['high_hz'] == 125 and $c['guard']['snr'] == 'noise everywhere: estimate capped'
    and 0 <= $c['guard']['applied'] <= 1 and 0 <= $c['guard']['held_back'] <= 1 and $c['guard']['harm'] is False
    and isinstance($c['guard']['loss_db'], float) and isinstance($c['guard']['added'], float)
    and $c['worst_band']['low_hz'] < $c['worst_band']['high_hz'] and isinstance($c['worst_band']['change_db'], float)" \
  && pass "--json: the summary's figures as JSON, no prose" || fail "--json: exit $rc: $out $err"
run clean short.tsv -o j.tsv --fs 250 -q --summary s.json
[ "$rc" -eq 0 ] && grep -q "Noise band not scored" out.txt && json_check s.json "$c['noise_band']['before'] is None
    and $c['noise_band']['not_scored'].startswith('Noise band not scored') and $c['worst_band'] is None" \
  && pass "--summary F: JSON into F, the prose printed; not scored is null and why" || fail "--summary: exit $rc: $out $err"
# A folder that is not there, for a file written after the cleaning: bad
# usage before any work (exit 2), nothing written.
for flag in --summary --save-chain -o; do
  out_flag=(-o nf.edf); [ "$flag" = -o ] && out_flag=()
  run clean sim.tsv "${out_flag[@]}" --fs 250 -q $flag no-such-folder/f.edf
  [ "$rc" -eq 2 ] && grep -q "no-such-folder/f.edf: the folder no-such-folder does not exist" err.txt && [ ! -e nf.edf ] \
    && pass "$flag into a missing folder refused first" || fail "$flag into a missing folder: exit $rc: $err"
done
# Values of the newer flags: --stream of a file that is not XDF, an empty
# --channel of the analyses: bad usage, exit 2.
run clean sim.tsv -o st.tsv --fs 250 -q --stream amp
[ "$rc" -eq 2 ] && grep -q -- "--stream: sim.tsv: not an XDF file" err.txt && [ ! -e st.tsv ] \
  && pass "--stream of a table refused" || fail "--stream of a table: exit $rc: $err"
run report rep-empty --from j.tsv --channel ""
[ "$rc" -eq 2 ] && grep -q -- "--channel: an empty value" err.txt && [ ! -e rep-empty ] \
  && pass "report --channel \"\" refused" || fail "report --channel '': exit $rc: $err"
run clean sim.tsv short.tsv -O batch --fs 250 -q
[ "$rc" -eq 0 ] && [ "$(tail -1 out.txt)" = "2 of 2 files cleaned" ] && pass "a batch ends with 2 of 2 files cleaned" \
  || fail "batch line: exit $rc: $out"
run clean sim.tsv bad.tsv -O batch --fs 250 -q --json
[ "$rc" -eq 1 ] && [ "$(tail -1 err.txt)" = "1 of 2 files cleaned" ] \
  && json_check out.txt "d['cleaned'] == 1 and d['of'] == 2 and len(d['failures']) == 1 and 'bad.tsv:51' in d['failures'][0]
    and d['files'][0]['channels'][0]['output'] == 'batch/sim.tsv'" \
  && pass "a batch with a failure: JSON of 1 of 2, the failure listed" || fail "batch --json: exit $rc: $out $err"

# 10. Ten NaN samples of an electrode ~64 mV off zero (a real recording):
# bridged as dnfkitd bridges a gap, said where, noted in the output. Before,
# the pre-filters restarted against the offset: 513x the RMS within 1 s.
# rms FILE COLUMN FIRST LAST: the RMS and the peak of a column's rows
# FIRST..LAST (data rows, 0-based, comment lines skipped).
rms() {
  awk -v c="$2" -v a="$3" -v b="$4" '/^#/ || NR == 1 { next } { i++ } i - 1 >= a && i - 1 <= b {
    s += $c * $c; n++; if ($c > m || -$c > m) m = ($c < 0 ? -$c : $c) } END { printf "%g %g\n", sqrt(s / n), m }' "$1"
}
ring=${datasets:+$datasets/ring-eeg/subject1-eyes-closed.tsv}
if [ -n "$ring" ] && [ -f "$ring" ]; then
  awk 'BEGIN { OFS = "\t" } NR >= 5001 && NR <= 5010 { $2 = "nan" } { print }' "$ring" > holes.tsv
  run clean holes.tsv -o holes-clean.tsv --fs 250 -q
  [ "$rc" -eq 0 ] && grep -q "non-finite samples 10 (bridged, the last finite values held: at 20.00 s, 10 samples)" out.txt \
    && pass "ten NaN samples bridged, said where" || fail "NaN summary: exit $rc: $out $err"
  [ "$(grep -n '^#' holes-clean.tsv)" = "5002:# gap 10 samples (non-finite), bridged" ] \
    && pass "the table notes the gap before its first row" || fail "gap note: $(grep -n '^#' holes-clean.tsv)"
  read -r before _ < <(rms holes-clean.tsv 3 2500 4999)
  read -r after peak < <(rms holes-clean.tsv 3 5000 7499)
  [ -n "$before" ] && [ -n "$peak" ] && awk -v b="$before" -v a="$after" -v p="$peak" 'BEGIN { exit !(b > 0 && a < 2 * b && p < 10 * b) }' \
    && pass "after the gap the output stays near its RMS ($before before, $after after, peak $peak)" \
    || fail "after the gap: RMS $before before, $after after, peak $peak"
  run clean holes.tsv -o holes-clean.edf --fs 250 -q
  [ "$rc" -eq 0 ] && grep -qa "gap 10 samples (non-finite), bridged" holes-clean.edf \
    && pass "an EDF output annotates the gap" || fail "EDF gap annotation: exit $rc: $err"
  # Several channels: a NaN reference of one is its own gap, named in its summary.
  awk 'BEGIN { OFS = "\t"; print "sample", "inner", "outer", "trigger" } NR >= 2501 && NR <= 2503 { $3 = "inf" } { print }' \
    "$ring" > named.tsv
  printf '[[channel]]\nlabel = "A"\nsignal = "inner"\nreference = "outer"\n[[channel]]\nlabel = "B"\nsignal = "outer"\nreference = "inner"\n' > two.toml
  run clean named.tsv -o two.tsv --fs 250 -q --config two.toml
  [ "$rc" -eq 0 ] && [ "$(grep -c "at 10.00 s, 3 samples" out.txt)" = 2 ] \
    && [ "$(grep -c '^# gap 3 samples (non-finite), bridged' two.tsv)" = 1 ] \
    && pass "several channels: each bridged, one note in the table" || fail "several channels: exit $rc: $out $err"
  run clean named.tsv -o two.tsv --fs 250 -q --config two.toml --summary two.json
  [ "$rc" -eq 0 ] && json_check two.json "[(c['label'], c['signal'], c['references'], c['output'], c['bridged_gaps'])
      for c in d['files'][0]['channels']] == [('A', 'inner', ['outer'], 'two.tsv', [{'first': 2500, 'at_s': 10.0, 'samples': 3}]),
      ('B', 'outer', ['inner'], 'two.tsv', [{'first': 2500, 'at_s': 10.0, 'samples': 3}])]" \
    && pass "several channels: --summary names each channel and its gaps" || fail "several channels --summary: exit $rc: $err"
else
  echo "skip: ../shared/datasets/ring-eeg not found: NaN samples of a real recording not checked"
fi

echo "$failures failure(s)"
[ "$failures" -eq 0 ]
