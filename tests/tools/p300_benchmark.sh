#!/usr/bin/env bash
# `dnfkit p300-benchmark` on the real recordings: one command gives the
# table, the JSON and the report. Skipped (exit 77) without the data.
# usage: p300_benchmark.sh DNFKIT SHARED_DATASETS PYTHON
set -u
dnfkit=$1 datasets=$2 python=$3
if [ ! -d "$datasets/ring-eeg" ]; then
  echo "skipped: $datasets/ring-eeg is missing (the real recordings; see the README)"
  exit 77
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
out=$("$dnfkit" p300-benchmark --datasets "$datasets" --report "$work/report" --json-file "$work/b.json") || {
  echo "FAIL: benchmark: $out"; exit 1; }
echo "$out" | tail -4
grep -q "P300 peak kept" <<<"$out" && grep -q "against the paper" <<<"$out" || { echo "FAIL: table"; exit 1; }
[ -s "$work/report/index.html" ] || { echo "FAIL: no report"; exit 1; }
"$python" - "$work/b.json" <<'PY' || exit 1
import json, math, sys
j = json.load(open(sys.argv[1]))
recs = j["recordings"]
assert len(recs) >= 6, len(recs)
for r in recs:
    assert r["epochs"] >= 5, r
    assert all(math.isfinite(v) for v in r["snr_db"].values()), r
# The inner column passes the waveform untouched: exactly 100 % kept.
assert all(abs(v - 1) < 1e-9 for v in j["peak_kept"]["signal"]), j["peak_kept"]["signal"]
# The filters keep a plausible share of the P300 (not zero, not doubled).
for k in ("dnf", "lms", "laplace"):
    assert all(0.3 < v < 1.7 for v in j["peak_kept"][k]), (k, j["peak_kept"][k])
print("ok: benchmark JSON")
PY
