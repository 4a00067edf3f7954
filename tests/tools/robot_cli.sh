#!/usr/bin/env bash
# `dnfkit robot` as a user runs it: JSON result, CSV log, plots, bad input.
# usage: robot_cli.sh DNFKIT PYTHON
set -u
dnfkit=$(realpath "$1") python=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
failures=0
pass() { echo "ok: $*"; }
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

out=$("$dnfkit" robot --learner cldl --seed 2 --steps 600 --json --log log.csv --plot plots) || fail "robot run: $out"
"$python" - "$out" <<'PY' && pass "JSON result" || fail "JSON: $out"
import json, sys
j = json.loads(sys.argv[1])
assert j["learner"] == "cldl" and j["seed"] == 2 and j["steps"] == 600, j
assert isinstance(j["success_step"], int) and j["success_step"] <= 600, j
assert j["error_integral"] > 0 and not j["lost"], j
PY
[ "$(head -1 log.csv)" = "step,error,action,reflex_action,predictive_action,distance_layer1,distance_layer2,distance_layer3,x,y,heading" ] \
  && pass "CSV header" || fail "CSV header: $(head -1 log.csv)"
[ "$(wc -l < log.csv)" -eq 601 ] && pass "one CSV row per step" || fail "rows: $(wc -l < log.csv)"
for f in trajectory.png trajectory.svg error.png error.svg; do
  [ -s "plots/$f" ] && pass "plot $f" || fail "plot $f missing"
done
# Same seed, same trial; the reflex alone never succeeds here.
a=$("$dnfkit" robot --learner sar --eta 0.0067 --seed 3 --steps 400 --noise 0.05 --json)
b=$("$dnfkit" robot --learner sar --eta 0.0067 --seed 3 --steps 400 --noise 0.05 --json)
[ -n "$a" ] && [ "$a" = "$b" ] && pass "deterministic for a seed" || fail "not deterministic: $a / $b"
"$dnfkit" robot --learner none --steps 1500 --json | grep -q '"success_step":null' && pass "reflex only" || fail "reflex only"
# Every learner succeeds at its default rate (no --eta) in the default
# world, and keeps the error down afterwards: its |E| over the last 1000
# steps is below a tenth of the reflex's alone. (A rule that diverges after
# an early success sits at or above the reflex's; one that learned, near 0.)
reflex=$("$dnfkit" robot --learner none --json)
for learner in cldl sar pam fcl echo ico; do
  out=$("$dnfkit" robot --learner "$learner" --json)
  "$python" - "$out" "$reflex" <<'PY' && pass "$learner succeeds at its default rate" || fail "$learner at its default rate: $out"
import json, sys
j, reflex = json.loads(sys.argv[1]), json.loads(sys.argv[2])
assert j["success_step"] is not None and not j["lost"], j
assert j["final_error_integral"] < 0.1 * reflex["final_error_integral"], (j, reflex)
PY
done
"$dnfkit" robot --help | grep -q "sar e^" && pass "help names the default rates" || fail "help lacks the default rates"
"$dnfkit" robot --layers 11,x >/dev/null 2>&1 && fail "bad --layers accepted" || pass "bad --layers rejected"
"$dnfkit" robot --learner hebb >/dev/null 2>&1 && fail "unknown learner accepted" || pass "unknown learner rejected"
out=$("$dnfkit" robot-experiments --which learners --seeds 2 --steps 300 2>&1) && grep -q "reflex only" <<<"$out" \
  && grep -q "ico, eta e^-5" <<<"$out" && pass "experiments table" || fail "experiments: $out"
out=$("$dnfkit" robot-experiments --which thesis-fcl --seeds 1 --steps 300 2>&1) \
  && grep -q "fcl, 10 hidden (10 each), eta e^-8 " <<<"$out" && grep -q "cldl, 2 hidden (11,11), eta e^2 " <<<"$out" \
  && grep -q "sum|E| to success" <<<"$out" && pass "thesis FCL vs CLDL table" || fail "thesis-fcl: $out"
echo "$failures failure(s)"
[ "$failures" -eq 0 ]
