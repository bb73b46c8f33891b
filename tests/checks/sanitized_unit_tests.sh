#!/usr/bin/env bash
# One module's unit tests (all modules' without MODULE) built with
# AddressSanitizer (leaks included) and UndefinedBehaviorSanitizer (every
# finding fatal): build-check/, made by `OBSFM_CHECKS=1 tools/setup.sh`.
#   tests/checks/sanitized_unit_tests.sh [MODULE] The end-to-end tests and the GPU backends
# (whose drivers are not ours to sanitize) are left to the main build.
set -euo pipefail
source "$(dirname "$0")/common.sh"
skip_without_check_build
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}
# The 165-image incremental mapping and the 90-image block mapped by both
# mappers take minutes under the sanitizers (the sfm module's checks came
# to 1170 of their 1200 s on a busy machine); the smaller blocks of the
# same test programs run the same code.
export GTEST_FILTER=${GTEST_FILTER:--IncrementalMapper.ASparsePairSetOrientsEveryImage:GlobalMapper.ObliqueBlockAsAccurateAsIncremental}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
# Not the runs on emulated CPUs (NAME_on_CPU): the sanitizers' shadow
# memory is not qemu-user's to map.
if [[ $# -gt 0 ]]; then
  ctest --test-dir "$CHECK_BUILD" --output-on-failure --no-tests=error -R "^$1/" \
    -E '_on_[A-Za-z]+$'
else
  ctest --test-dir "$CHECK_BUILD" --output-on-failure \
    -E '^(tests|host|checks)/|_on_[A-Za-z]+$'
fi
