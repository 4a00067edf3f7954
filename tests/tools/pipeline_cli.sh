#!/usr/bin/env bash
# The one cleaning pipeline as `dnfkit clean` users meet it: saved chains
# load whole, settings given beside a loaded chain must agree, chain keys
# are strictly typed, baselines are optional, a dnfkitd configuration is a
# `clean` configuration.
# usage: pipeline_cli.sh DNFKIT
set -u
dnfkit=$(realpath "$1")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
pass() { echo "ok: $*"; }
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
# column NAME FILE: that column of a TSV, by its header.
column() { awk -F'\t' -v name="$1" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == name) c = i; if (!c) { print "no column " name; exit } next } { print $c }' "$2"; }

cd "$work"
"$dnfkit" sim -o sim.tsv --seconds 30 --seed 4 >/dev/null || fail "sim"

# Saved with 150 taps, reloaded with the defaults: the chain is the saved one
# (it used to keep 50 taps and a delay of 75 and read its delay lines out of
# bounds, losing the trigger's onsets).
"$dnfkit" clean sim.tsv -o a.tsv --fs 250 -q --taps 150 --save-chain chain.toml >/dev/null || fail "save chain"
out=$("$dnfkit" clean sim.tsv -o b.tsv --fs 250 -q --load-chain chain.toml 2>&1) || fail "load chain: $out"
grep -q "DNF 150 taps, 3 layers, delay 75 samples, settings and weights from chain.toml" <<<"$out" \
  && pass "a loaded chain brings its settings" || fail "summary: $out"
[ "$(column trigger a.tsv | md5sum)" = "$(column trigger b.tsv | md5sum)" ] && [ "$(column trigger b.tsv | grep -c '^1$')" -gt 0 ] \
  && pass "the loaded chain keeps the trigger's onsets" || fail "trigger column differs after loading"
[ "$(column inner_dnf a.tsv | md5sum)" != "$(column inner_dnf b.tsv | md5sum)" ] && pass "the loaded weights take effect" \
  || fail "the loaded chain cleans like a fresh one"
if out=$("$dnfkit" clean sim.tsv -o c.tsv --fs 250 -q --load-chain chain.toml --eta 0 2>&1); then
  fail "--eta 0 beside a loaded chain accepted"
else
  grep -q "dnf.learning_rate = 0, the loaded chain has 0.01" <<<"$out" && [ ! -e c.tsv ] \
    && pass "a differing flag is an error naming both values" || fail "message: $out"
fi
"$dnfkit" clean sim.tsv -o c.tsv --fs 250 -q --load-chain chain.toml --taps 150 >/dev/null 2>&1 \
  && pass "an agreeing flag is accepted" || fail "--taps 150 beside its own chain refused"
if out=$("$dnfkit" clean sim.tsv -o c.tsv --fs 500 -q --load-chain chain.toml 2>&1); then fail "other fs accepted"; else
  grep -q "the chain ran at 250 Hz, the recording is at 500 Hz" <<<"$out" && pass "fs mismatch refused" || fail "fs: $out"
fi

# Strict types in clean's config, as in the daemon's.
printf '[dnf]\ntaps = 20\nnormalise = 3\n' > n.toml
out=$("$dnfkit" clean sim.tsv -o x.tsv --fs 250 --config n.toml 2>&1) && fail "normalise = 3 accepted" \
  || { grep -q "n.toml:3: dnf.normalise: expected true or false, got the integer 3" <<<"$out" && pass "normalise = 3 refused" || fail "$out"; }
printf '[prefilter]\nenabled = "no"\n' > e.toml
out=$("$dnfkit" clean sim.tsv -o x.tsv --fs 250 --config e.toml 2>&1) && fail "enabled = \"no\" accepted" \
  || { grep -q 'e.toml:2: prefilter.enabled: expected true or false, got the string "no"' <<<"$out" && pass "enabled = \"no\" refused" || fail "$out"; }
printf '[input]\nfs = "fast"\n' > i.toml
out=$("$dnfkit" clean sim.tsv -o x.tsv --config i.toml 2>&1) && fail "fs = \"fast\" accepted" \
  || { grep -q 'i.toml:2: input.fs: expected a number' <<<"$out" && pass "[input] typed too" || fail "$out"; }

# Baselines on request.
"$dnfkit" clean sim.tsv -o lean.tsv --fs 250 -q --baselines none >/dev/null || fail "--baselines none"
[ "$(head -1 lean.tsv)" = "$(printf 'time\tinner\tinner_dnf\tinner_remover\ttrigger\touter')" ] \
  && pass "--baselines none writes no baseline column" || fail "header: $(head -1 lean.tsv)"
"$dnfkit" clean sim.tsv -o full.tsv --fs 250 -q >/dev/null || fail "clean"
[ -s lean.tsv ] && [ "$(column inner_dnf lean.tsv | md5sum)" = "$(column inner_dnf full.tsv | md5sum)" ] \
  && pass "the DNF output does not depend on the baselines" || fail "DNF output changed with --baselines none"
out=$("$dnfkit" clean sim.tsv -o x.tsv --fs 250 -q --baselines lms,rls 2>&1) && fail "--baselines rls accepted" \
  || { grep -q "'rls': expected none, lms, nlms, laplace or regression" <<<"$out" && pass "unknown baseline refused" || fail "$out"; }

# A dnfkitd configuration cleans as the daemon did.
cat > d.toml <<'TOML'
[source]
type = "replay"
file = "sim.tsv"
fs = 250
[dnf]
learning_rate = 0.02
[[channel]]
label = "Cz"
signal = "inner"
reference = "outer"
[channel.dnf]
taps = 30
[[channel]]
label = "Pz"
signal = "inner"
reference = "outer"
TOML
out=$("$dnfkit" clean sim.tsv -o x.tsv --fs 250 -q --signal-column 2 --config d.toml 2>&1) \
  && fail "channel settings with columns but without --channel accepted" \
  || { grep -q "choose one with --channel LABEL, or give no column to clean them all" <<<"$out" \
       && pass "channel settings and columns need --channel" || fail "$out"; }
out=$("$dnfkit" clean sim.tsv -o x.tsv --fs 250 -q --config d.toml --channel Cz 2>&1) && grep -q "DNF 30 taps" <<<"$out" \
  && pass "--channel applies that channel's settings" || fail "--channel: $out"
out=$("$dnfkit" clean sim.tsv -o y.tsv --fs 250 -q --config d.toml --channel Pz 2>&1) && grep -q "DNF 50 taps" <<<"$out" \
  && pass "another channel, the file's settings" || fail "--channel Pz: $out"
out=$("$dnfkit" clean sim.tsv -o z.tsv --fs 250 -q --config d.toml --channel Fz 2>&1) && fail "unknown channel accepted" \
  || { grep -q "d.toml: no \[\[channel\]\] labelled 'Fz'" <<<"$out" && pass "unknown channel refused" || fail "$out"; }
# Every section of the daemon's is one of a `clean` configuration ([processing], [lsl] too).
printf '[processing]\nthreads = 1\n[stream]\ncounter = true\n[lsl]\nenabled = true\n' >> d.toml
out=$("$dnfkit" clean sim.tsv -o w.tsv --fs 250 -q --config d.toml --channel Cz 2>&1) && grep -q "DNF 30 taps" <<<"$out" \
  && pass "the daemon's [processing], [stream] and [lsl] sections are taken" || fail "daemon sections: $out"

echo "$failures failure(s)"
[ "$failures" -eq 0 ]
