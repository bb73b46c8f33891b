#!/usr/bin/env bash
# Runs a test program on an emulated x86-64 CPU (qemu-user), so that the
# baseline and AVX2 clones of run-time dispatched loops run, and are held
# to the same results, on a machine whose own CPU picks AVX-512:
#   tools/run_on_cpu.sh CPU PROGRAM [ARG...]
# CPU is a QEMU model: Nehalem (SSE4.2, no AVX), Haswell (AVX2, no AVX-512).
# Without qemu-x86_64 the test reads as skipped (exit 77), or fails when
# OBSFM_FAIL_ON_SKIP is set, as CI sets it.
set -euo pipefail
if (($# < 2)); then
  echo "usage: $0 CPU PROGRAM [ARG...]" >&2
  exit 2
fi
cpu=$1
shift
if ! command -v qemu-x86_64 > /dev/null; then
  if [[ "${OBSFM_FAIL_ON_SKIP:-0}" != 0 ]]; then
    echo "qemu-x86_64 (Debian qemu-user) is not installed and OBSFM_FAIL_ON_SKIP is set: failing" >&2
    exit 1
  fi
  echo "qemu-x86_64 (Debian qemu-user) is not installed: skipped" >&2
  exit 77
fi
# A forced OpenBLAS core type names the host's CPU, not the emulated one.
exec env -u OPENBLAS_CORETYPE qemu-x86_64 -cpu "$cpu" "$@"
