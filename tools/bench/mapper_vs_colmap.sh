#!/usr/bin/env bash
# obsfm map against COLMAP 3.8's mapper on the same synthetic database with
# ground truth: images oriented, pose errors after a similarity, time.
#   tools/bench/mapper_vs_colmap.sh [WORKDIR] [obsfm_bench_mapper flags...]
# OBSFM_BIN: the obsfm binary (default build/obsfm).
set -euo pipefail
cd "$(dirname "$0")/../.."
work=${1:-/tmp/obsfm-mapper-bench}
shift || true
rm -rf "$work" && mkdir -p "$work"
build/tools/bench/obsfm_bench_mapper --out "$work" "$@"

# Peak memory of each mapper when GNU time is installed.
measure=()
[ -x /usr/bin/time ] && measure=(/usr/bin/time -f "%M" -o)

start=$(date +%s.%N)
${measure[@]:+"${measure[@]}" "$work/obsfm.kb"} "${OBSFM_BIN:-build/obsfm}" -v 0 map --database "$work/database.db" --images "$work" \
  --out "$work/obsfm" > "$work/obsfm.log" 2>&1
obsfm_s=$(echo "$(date +%s.%N) - $start" | bc)

mkdir -p "$work/colmap" "$work/colmap_txt"
start=$(date +%s.%N)
QT_QPA_PLATFORM=offscreen ${measure[@]:+"${measure[@]}" "$work/colmap.kb"} \
  colmap mapper --database_path "$work/colmap.db" \
  --image_path "$work" --output_path "$work/colmap" > "$work/colmap.log" 2>&1
colmap_s=$(echo "$(date +%s.%N) - $start" | bc)
QT_QPA_PLATFORM=offscreen colmap model_converter --input_path "$work/colmap/0" \
  --output_path "$work/colmap_txt" --output_type TXT > /dev/null 2>&1

peak() { [ -f "$1" ] && echo ", $(( $(tail -1 "$1") / 1024 )) MB peak"; }
echo "obsfm map: ${obsfm_s} s$(peak "$work/obsfm.kb")"
build/tools/bench/obsfm_compare_models "$work/truth" "$work/obsfm/sparse"
echo "colmap mapper: ${colmap_s} s$(peak "$work/colmap.kb")"
build/tools/bench/obsfm_compare_models "$work/truth" "$work/colmap_txt"
