#!/usr/bin/env bash
# Every libFuzzer target of the sanitized build for SECONDS each (default
# 600), one after the other; stops at the first finding, whose input is kept
# (OBSFM_FUZZ_FINDINGS, default /tmp/obsfm-fuzz-findings).
#   OBSFM_CHECKS=1 tools/setup.sh   # once: build-check/
#   tools/bench/fuzz.sh [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds=${1:-600}
for target in fuzz/corpus/*/; do
  tests/checks/fuzz.sh "$(basename "$target")" "$seconds"
done
