#!/usr/bin/env bash
# Builds the seed corpora of the fuzz harnesses from the real files (never committed):
#   fuzz/make_seed_corpus.sh OUT_DIR  ->  OUT_DIR/<harness>/ for every harness in fuzz/
# ASF: datasets/cmu/08/*.asf; AMC: the first 200 frames of 08_01 and the first 20 of the other subject-08 trials
# (short inputs keep executions fast); KMP: artifacts/*.pb; config: artifacts/config/*.pbtxt; scenario:
# artifacts/scenarios/*.pbtxt. The regression inputs of fuzz/regressions/<harness>/ are added too.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:?usage: make_seed_corpus.sh OUT_DIR}"
cmu="$root/datasets/cmu/08"
[ -f "$cmu/08.asf" ] || { echo "make_seed_corpus.sh: $cmu/08.asf missing (run datasets/fetch_cmu.sh)" >&2; exit 1; }
for h in asf_fuzzer amc_fuzzer kmp_artifact_fuzzer planner_config_fuzzer scenario_fuzzer; do
  mkdir -p "$out/$h"
  if [ -d "$root/fuzz/regressions/$h" ]; then
    find "$root/fuzz/regressions/$h" -maxdepth 1 -type f ! -name '.*' -exec cp {} "$out/$h/" \;
  fi
done
cp "$cmu"/*.asf "$out/asf_fuzzer/"
# AMC: header plus frames 1..N (the frame-number line N+1 ends the cut); CRLF kept as in the file
cut_amc() {  # file frames out
  awk -v stop="$(( $2 + 1 ))" '{ line = $0; sub(/\r$/, "", line); if (line == stop) exit; print }' "$1" > "$3"
}
first=1
for amc in "$cmu"/*.amc; do
  name="$(basename "$amc" .amc)"
  if [ "$first" = 1 ]; then cut_amc "$amc" 200 "$out/amc_fuzzer/$name.200.amc"; first=0; fi
  cut_amc "$amc" 20 "$out/amc_fuzzer/$name.20.amc"
done
cp "$root"/artifacts/*.pb "$out/kmp_artifact_fuzzer/"
cp "$root"/artifacts/config/*.pbtxt "$out/planner_config_fuzzer/"
cp "$root"/artifacts/scenarios/*.pbtxt "$out/scenario_fuzzer/"
for h in "$out"/*/; do echo "seed corpus $(basename "$h"): $(find "$h" -type f | wc -l) files"; done
