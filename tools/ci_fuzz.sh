#!/usr/bin/env bash
# Builds the libFuzzer harnesses of fuzz/ with clang (ASan + UBSan + libFuzzer, own build dir, only the fuzz
# targets and what they link) and runs each for a bounded time on seed corpora made from the real files.
# Exits non-zero on any finding (crash, hang > 5 s, leak, sanitizer report, out-of-memory); prints the
# executions run per harness. Findings are left in $build/fuzz/findings/<harness>/.
#
#   tools/ci_fuzz.sh                          # every harness 30 s, 2 at a time
#   GAITSYNTH_FUZZ_SECONDS=300 tools/ci_fuzz.sh
# Environment: GAITSYNTH_FUZZ_SECONDS (30) per harness, GAITSYNTH_FUZZ_JOBS (2) harnesses at a time,
# GAITSYNTH_FUZZ_BUILD_DIR (build-fuzz), GAITSYNTH_FUZZ_HARNESSES (all) space-separated subset,
# GAITSYNTH_FUZZ_CORPUS_DIR ($build/fuzz/corpus; kept between runs, so a long run continues where it stopped).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds="${GAITSYNTH_FUZZ_SECONDS:-30}"
jobs="${GAITSYNTH_FUZZ_JOBS:-2}"
build="${GAITSYNTH_FUZZ_BUILD_DIR:-$root/build-fuzz}"
harnesses="${GAITSYNTH_FUZZ_HARNESSES:-asf_fuzzer amc_fuzzer kmp_artifact_fuzzer planner_config_fuzzer scenario_fuzzer}"
corpus="${GAITSYNTH_FUZZ_CORPUS_DIR:-$build/fuzz/corpus}"
start=$(date +%s)

# build: clang, fuzzers only (no tests, benchmarks or Python module)
# -O1 with assertions on (Eigen's bounds checks are findings too), as libFuzzer recommends; compiles fast
CC=clang CXX=clang++ cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release "-DCMAKE_CXX_FLAGS_RELEASE=-O1 -g" \
  -DGAITSYNTH_BUILD_FUZZERS=ON \
  -DGAITSYNTH_BUILD_TESTS=OFF -DGAITSYNTH_BUILD_BENCH=OFF -DGAITSYNTH_BUILD_PYTHON=OFF >/dev/null
# shellcheck disable=SC2086
cmake --build "$build" -j2 --target $harnesses
echo "ci_fuzz: built in $(( $(date +%s) - start )) s"

# seeds from the real files, merged into the (possibly existing) corpus
seeds="$build/fuzz/seeds"
rm -rf "$seeds"
"$root/fuzz/make_seed_corpus.sh" "$seeds"
findings="$build/fuzz/findings"
logs="$build/fuzz/logs"
rm -rf "$findings"
mkdir -p "$findings" "$logs"

run_one() {  # harness
  local h="$1"
  mkdir -p "$corpus/$h" "$findings/$h"
  local rc=0
  # -timeout: a hang; -rss_limit_mb: runaway memory; leaks are findings too (ASan's LeakSanitizer)
  "$build/fuzz/$h" "$corpus/$h" "$seeds/$h" -max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$findings/$h/" >"$logs/$h.log" 2>&1 || rc=$?
  echo "$rc" >"$logs/$h.rc"
}
export -f run_one
export build corpus seeds seconds findings logs
# shellcheck disable=SC2086
printf '%s\n' $harnesses | xargs -P "$jobs" -I{} bash -c 'run_one {}'

status=0
printf '%-24s %12s %8s %10s  %s\n' harness executions exec/s corpus result
for h in $harnesses; do
  rc="$(cat "$logs/$h.rc")"
  execs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$logs/$h.log" | tail -1)"
  speed="$(sed -n 's/^stat::average_exec_per_sec: *//p' "$logs/$h.log" | tail -1)"
  files="$(find "$corpus/$h" -type f | wc -l)"
  result=ok
  if [ "$rc" != 0 ] || [ -n "$(find "$findings/$h" -type f)" ]; then
    result="FINDING (exit $rc): $(find "$findings/$h" -type f | head -3 | tr '\n' ' ')"
    status=1
    grep -m1 -E 'ERROR: |runtime error|gaitsynth fuzz finding' "$logs/$h.log" || true
  fi
  printf '%-24s %12s %8s %10s  %s\n' "$h" "${execs:-?}" "${speed:-?}" "$files" "$result"
done
echo "ci_fuzz: ${seconds} s per harness, total wall time $(( $(date +%s) - start )) s; logs in $logs"
exit "$status"
