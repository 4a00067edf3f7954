#!/usr/bin/env bash
# Several channels in one pass (issue 24): a --config with [[channel]]
# tables cleans every channel of a multi-channel file, each exactly as a
# one-channel run (--channel LABEL) cleans it; the chains of all channels
# save and load as one file; a channel may take several references, from
# TOML lists, --reference-column 3,5 and [input] alike.
# usage: channels_cli.sh DNFKIT
set -u
dnfkit=$(realpath "$1")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
pass() { echo "ok: $*"; }
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
column() { awk -F'\t' -v name="$1" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == name) c = i; if (!c) { print "no column " name; exit } next } { print $c }' "$2"; }

cd "$work"
electrodes=64
"$dnfkit" sim --electrodes $electrodes --seconds 8 -o cap.edf >/dev/null || fail "sim --electrodes"
{
  printf '[dnf]\ntaps = 24\n[stream]\ntrigger = "none"\n'
  for k in $(seq 1 $electrodes); do printf '[[channel]]\nlabel = "E%d"\nsignal = "inner%d"\nreference = "outer%d"\n' "$k" "$k" "$k"; done
} > cap.toml
# [stream] trigger names a channel the file lacks: a clear error.
out=$("$dnfkit" clean cap.edf -o all.tsv -q --config cap.toml 2>&1) && fail "a missing trigger channel accepted" \
  || { grep -q "cap.toml: stream.trigger: no source channel 'none'" <<<"$out" && pass "a missing trigger channel is named" || fail "$out"; }
sed -i '/^\[stream\]/d; /^trigger = "none"/d' cap.toml

mkdir per
out=$("$dnfkit" clean cap.edf -O per --config cap.toml --threads 2 --save-chain chains.toml 2>&1) || fail "one pass: $out"
grep -q "cap.edf: $electrodes channels in one pass" <<<"$out" && pass "$electrodes channels in one pass" || fail "summary: $out"
same=0
for k in $(seq 1 $electrodes); do
  "$dnfkit" clean cap.edf -o one.tsv -q --config cap.toml --channel "E$k" >/dev/null && cmp -s one.tsv "per/cap.E$k.tsv" && same=$((same + 1))
done
[ "$same" -eq "$electrodes" ] && pass "every channel byte-identical to its one-channel run" \
  || fail "$same of $electrodes channels identical to their one-channel runs"
cmp -s per/cap.E1.tsv per/cap.E2.tsv && fail "two electrodes cleaned alike" || pass "each channel its own data"

# One table: each channel's columns by its signal's label (issue 35: the
# input's labels kept, the signal beside what is cleaned of it).
"$dnfkit" clean cap.edf -o all.tsv -q --config cap.toml --baselines lms >/dev/null || fail "one table"
[ "$(head -1 all.tsv | cut -f1-7)" = "$(printf 'time\tinner1\tinner1_dnf\tinner1_remover\tinner1_lms\tinner1_reference\tinner2')" ] \
  && pass "columns SIGNAL, SIGNAL_dnf, ..., SIGNAL_reference per channel" || fail "header $(head -1 all.tsv | cut -f1-7)"
"$dnfkit" clean cap.edf -o e7.tsv -q --config cap.toml --channel E7 --baselines lms >/dev/null
[ "$(head -1 e7.tsv)" = "$(printf 'time\tinner7\tinner7_dnf\tinner7_remover\tinner7_lms\ttrigger\touter7')" ] \
  && [ "$(column inner7_dnf all.tsv | md5sum)" = "$(column inner7_dnf e7.tsv | md5sum)" ] \
  && [ "$(column inner7_lms all.tsv | md5sum)" = "$(column inner7_lms e7.tsv | md5sum)" ] \
  && [ "$(column inner7_reference all.tsv | md5sum)" = "$(column outer7 e7.tsv | md5sum)" ] \
  && pass "the table's columns are the one-channel run's" || fail "table columns of E7 differ from --channel E7"
# The analyses read the table, a channel chosen by its signal's label.
out=$("$dnfkit" psd all.tsv --column inner7_dnf 2>&1) && pass "psd reads a column of a table of many channels" \
  || fail "psd: $out"
out=$("$dnfkit" report rep --from all.tsv 2>&1) && fail "report chose one of many channels" \
  || { grep -q "cleaned channels inner1, inner2, .*: name one (--channel)" <<<"$out" && pass "report asks which channel" \
       || fail "report: $out"; }
out=$("$dnfkit" report rep --from all.tsv --channel inner3 2>&1) && fail "report without laplace column" \
  || { grep -q "no report column 'laplace'" <<<"$out" && pass "report names what a table lacks" || fail "report: $out"; }
"$dnfkit" clean cap.edf -o allb.edf -q --config cap.toml --baselines lms,laplace >/dev/null \
  && out=$("$dnfkit" report rep --from allb.edf --channel inner3 2>&1) && pass "report draws one channel of an EDF table" \
  || fail "report --channel: $out"

# Channels with different delays (docs/cleaning.md's example: 24 and 50
# taps) share one table on the longer delay: the shorter one's column is its
# one-channel output delayed by the difference, its first rows 0 (issue 35).
printf '[dnf]\ntaps = 24\n[[channel]]\nlabel = "E1"\nsignal = "inner1"\nreference = "outer1"\n[[channel]]\nlabel = "E2"\nsignal = "inner2"\nreference = "outer2"\n[channel.dnf]\ntaps = 50\n' > mixed.toml
out=$("$dnfkit" clean cap.edf -o mixed.tsv -q --config mixed.toml 2>&1) || fail "different delays in one table: $out"
"$dnfkit" clean cap.edf -o m1.tsv -q --config mixed.toml --channel E1 >/dev/null
"$dnfkit" clean cap.edf -o m2.tsv -q --config mixed.toml --channel E2 >/dev/null
# E1 lags 12 samples, E2 25: E1's column is its own output 13 rows later.
[ "$(column inner2_dnf mixed.tsv | md5sum)" = "$(column inner2_dnf m2.tsv | md5sum)" ] \
  && [ "$(column inner1_dnf mixed.tsv | head -13 | sort -u)" = "0" ] \
  && [ "$(column inner1_dnf mixed.tsv | tail -n +14 | md5sum)" = "$(column inner1_dnf m1.tsv | head -n -13 | md5sum)" ] \
  && [ "$(column trigger mixed.tsv | md5sum)" = "$(column trigger m2.tsv | md5sum)" ] \
  && pass "different delays: one table on the longer delay" || fail "different delays: $(head -3 mixed.tsv)"

# The chains of every channel, saved in one pass, continue in the next.
grep -c '^\[\[channel\]\]' chains.toml | grep -qx "$electrodes" && pass "one saved chain per channel" || fail "chains.toml"
mkdir again
out=$("$dnfkit" clean cap.edf -O again --config cap.toml --load-chain chains.toml 2>&1) || fail "load chains: $out"
grep -q "settings and weights from chains.toml" <<<"$out" && ! cmp -s again/cap.E3.tsv per/cap.E3.tsv \
  && pass "the loaded chains take effect" || fail "loaded chains: $out"
sed 's/taps = 24/taps = 30/' cap.toml > other.toml
out=$("$dnfkit" clean cap.edf -O again --config other.toml --load-chain chains.toml 2>&1) && fail "other taps accepted" \
  || { grep -q "dnf.taps = 30, the loaded chain has 24" <<<"$out" && pass "settings that differ from the chains are refused" || fail "$out"; }
printf '[[channel]]\nlabel = "X"\nsignal = "inner1"\nreference = "outer1"\n' >> cap.toml
out=$("$dnfkit" clean cap.edf -O again --config cap.toml --load-chain chains.toml 2>&1) && fail "a channel without chain accepted" \
  || { grep -q "chains.toml: no chain for the channel 'X'" <<<"$out" && pass "a channel without a saved chain is named" || fail "$out"; }
printf '[[channel]]\nlabel = "Y"\nsignal = "inner99"\nreference = "outer1"\n' > bad.toml
out=$("$dnfkit" clean cap.edf -o x.tsv --config bad.toml 2>&1) && fail "unknown source channel accepted" \
  || { grep -q "bad.toml: channel\[0\] of cap.edf: signal: no source channel 'inner99'" <<<"$out" && pass "an unknown source channel is named" || fail "$out"; }

# Several references: TOML list, --reference-column and [input] give one chain.
"$dnfkit" sim --electrodes 2 --seconds 20 -o two.tsv >/dev/null
printf '[[channel]]\nlabel = "Cz"\nsignal = "inner1"\nreference = ["outer1", "outer2"]\n' > k.toml
"$dnfkit" clean two.tsv -o k1.tsv -q --fs 250 --config k.toml --channel Cz >/dev/null || fail "K = 2 from TOML"
"$dnfkit" clean two.tsv -o k2.tsv -q --fs 250 --signal-column 2 --reference-column 3,5 --trigger-column 0 >/dev/null || fail "--reference-column 3,5"
printf '[input]\nfs = 250\nsignal_column = 2\nreference_column = [3, 5]\ntrigger_column = 0\n' > in.toml
"$dnfkit" clean two.tsv -o k3.tsv -q --config in.toml >/dev/null || fail "[input] reference_column = [3, 5]"
"$dnfkit" clean two.tsv -o k0.tsv -q --fs 250 --signal-column 2 --reference-column 3 --trigger-column 0 >/dev/null
cmp -s k1.tsv k2.tsv && cmp -s k2.tsv k3.tsv && pass "one chain of two references, however named" || fail "K = 2 runs differ"
cmp -s k0.tsv k2.tsv && fail "the second reference changed nothing" || pass "the second reference takes part"
"$dnfkit" clean two.tsv -o k.tsv -q --fs 250 --signal-column 2 --reference-column 3,5 --save-chain k.toml.saved >/dev/null
grep -q '^references = 2' k.toml.saved && pass "a saved chain names its references" || fail "saved chain: $(head -5 k.toml.saved)"
out=$("$dnfkit" clean two.tsv -o x.tsv -q --fs 250 --signal-column 2 --reference-column 3 --load-chain k.toml.saved 2>&1) \
  && fail "a chain of two references loaded for one" || { grep -q "k.toml.saved: the chain takes 2 reference(s), 1 given" <<<"$out" && pass "reference count checked on load" || fail "$out"; }

echo "$failures failure(s)"
[ "$failures" -eq 0 ]
