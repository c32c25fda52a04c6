#!/usr/bin/env bash
# Runs every libFuzzer target of a GLVL_BUILD_FUZZERS build for SECONDS each, JOBS at a time, from
# its committed corpus (tests/fuzz/corpus/<target>, never written to): new inputs go to
# BUILD/fuzz-corpus/<target>, a finding to BUILD/fuzz-findings/<target>-crash-... with the
# fuzzer's log beside it. Exits non-zero when any target found something.
#   tests/fuzz/run_fuzzers.sh BUILD SECONDS JOBS
set -euo pipefail
build=$1 seconds=$2 jobs=$3
here=$(cd "$(dirname "$0")" && pwd)
targets=$(sed -n 's/^set(GLVL_FUZZ_TARGETS \(.*\))$/\1/p' "$here/CMakeLists.txt")
mkdir -p "$build/fuzz-findings"
run_one() {
  local name=$1 build=$2 seconds=$3 here=$4
  mkdir -p "$build/fuzz-corpus/$name"
  local log="$build/fuzz-findings/$name.log"
  # Leak checks off, as in `make sanitize`: GDAL's and OpenCV's caches live until exit.
  if ASAN_OPTIONS=detect_leaks=0:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1 \
      "$build/tests/fuzz/${name}_fuzzer" -max_total_time="$seconds" -timeout=30 \
      -rss_limit_mb=3072 -print_final_stats=1 -artifact_prefix="$build/fuzz-findings/$name-" \
      "$build/fuzz-corpus/$name" "$here/corpus/$name" >"$log" 2>&1; then
    echo "fuzz $name: $(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | sed 's/.*: //') runs in ${seconds} s, no finding"
  else
    echo "fuzz $name: FINDING; the log: $log"
    tail -40 "$log"
    return 1
  fi
}
export -f run_one
status=0
printf '%s\n' $targets | xargs -P "$jobs" -I{} bash -c 'run_one "$@"' _ {} "$build" "$seconds" "$here" \
  || status=1
exit $status
