#!/usr/bin/env bash
# Runs every fuzz target in BUILD_DIR (configured with -DDNFKIT_FUZZ=ON and
# built with --target dnfkit_fuzzers) for SECONDS_PER_TARGET each: first
# over its regression inputs (regressions/<target>/ beside this script),
# then fuzzing from the generated seed corpus. Fails on any crash, leak,
# timeout (-timeout s per input), out-of-memory or sanitizer report;
# findings land in BUILD_DIR/fuzz-run/artifacts/<target>/.
# Usage: run_fuzzers.sh BUILD_DIR SECONDS_PER_TARGET [TARGET...]
set -uo pipefail

if [ $# -lt 2 ]; then
  echo "usage: $0 BUILD_DIR SECONDS_PER_TARGET [TARGET...]" >&2
  exit 2
fi
build=$(cd "$1" && pwd)
seconds=$2
shift 2
here=$(cd "$(dirname "$0")" && pwd)
bin=$build/tests/fuzz
work=$build/fuzz-run
timeout_per_input=${FUZZ_TIMEOUT:-10}

rm -rf "$work"
mkdir -p "$work"
# The targets' scratch files (every input is written to one): in memory
# where /dev/shm exists, which is ten times faster than a disk here.
scratch=$(mktemp -d -p /dev/shm dnfkit-fuzz.XXXXXX 2>/dev/null || mktemp -d -p "$work")
trap 'rm -rf "$scratch"' EXIT
export TMPDIR=$scratch
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
"$bin/dnfkit_fuzz_seeds" "$work/seeds" || { echo "fuzz: the seed generator failed" >&2; exit 1; }

targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  for exe in "$bin"/fuzz_*; do targets+=("${exe##*/fuzz_}"); done
fi

failed=()
for target in "${targets[@]}"; do
  exe=$bin/fuzz_$target
  log=$work/$target.log
  mkdir -p "$work/corpus/$target" "$work/artifacts/$target" "$work/seeds/$target"
  options=(-timeout="$timeout_per_input" -rss_limit_mb=2048 -artifact_prefix="$work/artifacts/$target/")

  # One process per regression input, so that every failing one is named.
  regression_failed=0
  for input in "$here/regressions/$target"/*; do
    [ -e "$input" ] || continue
    replay_log=$work/$target.regression-${input##*/}.log
    if ! "$exe" "${options[@]}" "$input" >"$replay_log" 2>&1; then
      echo "fuzz_$target: FAILED on the regression input ${input#"$here"/} (log: $replay_log)"
      grep -E "^SUMMARY|runtime error|invariant|terminate|ERROR: libFuzzer" "$replay_log" | head -n 3
      regression_failed=1
    fi
  done
  if [ $regression_failed -ne 0 ]; then
    failed+=("$target")
    continue
  fi

  # New inputs go to corpus/<target>; the seeds are read, never written.
  "$exe" "${options[@]}" -max_total_time="$seconds" -print_final_stats=1 \
    "$work/corpus/$target" "$work/seeds/$target" >"$log" 2>&1
  status=$?
  executions=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -n 1)
  coverage=$(grep -oE 'cov: [0-9]+ ft: [0-9]+' "$log" | tail -n 1)
  if [ $status -ne 0 ]; then
    echo "fuzz_$target: FAILED (exit $status, ${executions:-?} executions; log: $log)"
    grep -E "^(SUMMARY|==[0-9]+==ERROR)|runtime error|invariant|terminate|Test unit written|out-of-memory|timeout" "$log" | tail -n 8
    failed+=("$target")
  else
    echo "fuzz_$target: ${executions:-?} executions in ${seconds} s, ${coverage:-no coverage line}, no finding"
  fi
done

if [ ${#failed[@]} -ne 0 ]; then
  echo "fuzz: failed targets: ${failed[*]}"
  echo "fuzz: $((${#targets[@]} - ${#failed[@]})) passed, ${#failed[@]} failed"
  exit 1
fi
echo "fuzz: ${#targets[@]} passed, 0 failed"
