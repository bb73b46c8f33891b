#!/usr/bin/env bash
# Pair selection scaling: tests and time per image for 1k..1M images of a
# five-camera block (SDC), and the exhaustive test up to 10k for contrast.
#   tools/bench/pairs_scaling.sh [build]
set -euo pipefail
bin=${1:-build}/tools/bench/obsfm_bench_pairs
for n in 1000 10000 100000 1000000; do "$bin" --images "$n"; done
for n in 1000 10000; do "$bin" --images "$n" --no-sdc; done
