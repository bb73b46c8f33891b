# Sourced by the checks: where the sanitized build is, and how a missing one
# reads (skipped, exit 77; failed under OBSFM_FAIL_ON_SKIP=1, as in CI).
CHECK_BUILD=${OBSFM_CHECK_BUILD_DIR:-"$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)/build-check"}

skip_without_check_build() {
  [[ -f "$CHECK_BUILD/CTestTestfile.cmake" ]] && return 0
  echo "no sanitized build in $CHECK_BUILD (make it with OBSFM_CHECKS=1 tools/setup.sh)"
  if [[ "${OBSFM_FAIL_ON_SKIP:-0}" == 1 ]]; then
    echo "OBSFM_FAIL_ON_SKIP is set: failing"
    exit 1
  fi
  exit 77
}
