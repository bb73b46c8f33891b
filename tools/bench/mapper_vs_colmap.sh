#!/usr/bin/env bash
# obsfm map (incremental and global) against COLMAP 3.8's mapper on the same
# synthetic database with ground truth: images oriented, pose errors after a
# similarity, time.
#   tools/bench/mapper_vs_colmap.sh [WORKDIR] [obsfm_bench_mapper flags...]
# OBSFM_BIN: the obsfm binary (default build/obsfm); MAPPERS: which mappers,
# in order (default: incremental global colmap).
set -euo pipefail
cd "$(dirname "$0")/../.."
work=${1:-/tmp/obsfm-mapper-bench}
shift || true
# REUSE=1: map the database an earlier run generated (generating 2000
# images takes minutes).
if [ "${REUSE:-0}" = 1 ] && [ -f "$work/database.db" ]; then
  echo "reusing $work/database.db"
else
  rm -rf "$work" && mkdir -p "$work"
  build/tools/bench/obsfm_bench_mapper --out "$work" "$@"
fi

# Peak memory of each mapper when GNU time is installed.
measure=()
[ -x /usr/bin/time ] && measure=(/usr/bin/time -f "%M" -o)

peak() { [ -f "$1" ] && echo ", $(( $(tail -1 "$1") / 1024 )) MB peak"; }
for mapper in ${MAPPERS:-incremental global colmap}; do
  start=$(date +%s.%N)
  if [ "$mapper" = colmap ]; then
    mkdir -p "$work/colmap" "$work/colmap_txt"
    QT_QPA_PLATFORM=offscreen ${measure[@]:+"${measure[@]}" "$work/colmap.kb"} \
      colmap mapper --database_path "$work/colmap.db" \
      --image_path "$work" --output_path "$work/colmap" > "$work/colmap.log" 2>&1
    seconds=$(echo "$(date +%s.%N) - $start" | bc)
    QT_QPA_PLATFORM=offscreen colmap model_converter --input_path "$work/colmap/0" \
      --output_path "$work/colmap_txt" --output_type TXT > /dev/null 2>&1
    echo "colmap mapper: ${seconds} s$(peak "$work/colmap.kb")"
    build/tools/bench/obsfm_compare_models "$work/truth" "$work/colmap_txt"
  else
    ${measure[@]:+"${measure[@]}" "$work/$mapper.kb"} "${OBSFM_BIN:-build/obsfm}" -v 0 map \
      --database "$work/database.db" --images "$work" --mapper "$mapper" \
      --out "$work/$mapper" > "$work/$mapper.log" 2>&1
    seconds=$(echo "$(date +%s.%N) - $start" | bc)
    echo "obsfm map --mapper $mapper: ${seconds} s$(peak "$work/$mapper.kb")"
    build/tools/bench/obsfm_compare_models "$work/truth" "$work/$mapper/sparse"
  fi
done
