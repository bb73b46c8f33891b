#!/usr/bin/env bash
# Checks (or with --fix, applies) clang-format on every C++, GLSL and OpenCL
# source file of the repository. Exit code 1 when a file needs formatting.
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(git ls-files '*.h' '*.cc' '*.cpp' '*.hpp' '*.comp' '*.cl' \
  '*.glsl')
if [[ "${1:-}" == "--fix" ]]; then
  clang-format -i "${files[@]}"
  exit 0
fi
bad=0
for f in "${files[@]}"; do
  if ! clang-format --dry-run -Werror "$f" >/dev/null 2>&1; then
    echo "needs clang-format: $f"
    bad=1
  fi
done
exit $bad
