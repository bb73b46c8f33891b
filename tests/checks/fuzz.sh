#!/usr/bin/env bash
# Runs one libFuzzer target of the sanitized build for SECONDS (default 60)
# from its committed seed corpus; new inputs go to a scratch corpus, so the
# committed one stays as it is. A crash, leak, timeout (10 s an input) or
# memory blow-up (2 GB) fails with the input saved and named.
#   tests/checks/fuzz.sh TARGET [SECONDS]
set -euo pipefail
source "$(dirname "$0")/common.sh"
target=$1
seconds=${2:-60}
skip_without_check_build
seeds="$(cd "$(dirname "$0")/../.." && pwd)/fuzz/corpus/$target"
binary="$CHECK_BUILD/fuzz/${target}_fuzz"
[[ -x "$binary" && -d "$seeds" ]] || { echo "missing $binary or $seeds"; exit 1; }
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
mkdir -p "$scratch/corpus" "$scratch/findings"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1}
if ! "$binary" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$scratch/findings/" \
    "$scratch/corpus" "$seeds" 2>"$scratch/log"; then
  tail -60 "$scratch/log"
  keep=${OBSFM_FUZZ_FINDINGS:-/tmp/obsfm-fuzz-findings}
  mkdir -p "$keep" && cp "$scratch"/findings/* "$keep"/ 2>/dev/null || true
  echo "fuzz target $target failed; the input is in $keep"
  exit 1
fi
grep -E "^stat::number_of_executed_units|^#[0-9]+ +DONE" "$scratch/log" || true
echo "fuzz target $target: no finding in $seconds s"
