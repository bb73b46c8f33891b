#!/usr/bin/env bash
# The whole check of a machine with a GPU, in under 8 minutes: the devices
# found, the parity tests of the GPU backends against the CPU path, then the
# SIFT bench at 1536 x 1024 and 3200 x 2400 (kernel rates against the
# device's measured peaks) and the matching bench at 8192 features a pair
# (synthetic descriptors: the count is exact), the Vulkan kernel with and
# without the integer dot product. Every step has its own time limit, so
# one that hangs costs only its share; the log goes to stdout and, when OUT
# is set, to $OUT/gpu_check.log.
#   tools/bench/gpu_check.sh [BUILD] [IMAGE]
# BUILD: a built tree (default build); IMAGE: the image the benches resize
# (default: a Brighton copy under tests/data, so that a bare checkout has
# one). Exit code: the number of steps that failed.
set -uo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}
image=${2:-tests/data/brighton_beach/images/DJI_0018.JPG}
failed=0
if [[ -n "${OUT:-}" ]]; then
  exec > >(tee "$OUT/gpu_check.log") 2>&1
fi

step() {  # step SECONDS NAME COMMAND...
  local limit=$1 name=$2
  shift 2
  echo "== $name (limit ${limit} s)"
  local start=$SECONDS
  timeout --kill-after=10 "$limit" "$@"
  local rc=$?
  echo "== $name: exit $rc after $((SECONDS - start)) s"
  ((rc == 0)) || failed=$((failed + 1))
}

echo "gpu check $(date -u +%FT%TZ) on $(uname -n)"
command -v nvidia-smi > /dev/null && nvidia-smi -L
step 30 devices "$build/obsfm" devices
step 180 "parity tests" ctest --test-dir "$build" --output-on-failure \
  -R '^host/'
step 120 "sift bench" "$build/tools/bench/obsfm_bench_sift" "$image" \
  --sizes 1536x1024,3200x2400 --no-vlfeat-loops
step 120 "matching bench" "$build/tools/bench/obsfm_bench_matching" \
  --sizes 8192 --pairs 32 --backends cpu,vulkan,opencl
# The Vulkan kernel's other form: bytes multiplied one by one, not by the
# integer dot product the device may have (obsfm devices says).
step 90 "matching bench, no integer dot product" env OBSFM_VK_INTEGER_DOT=0 \
  "$build/tools/bench/obsfm_bench_matching" --sizes 8192 --pairs 32 \
  --backends vulkan
echo "gpu check: $failed step(s) failed"
exit "$failed"
