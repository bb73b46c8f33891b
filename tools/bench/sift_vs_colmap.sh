#!/usr/bin/env bash
# Correct matches of obsfm's SIFT against COLMAP 3.8's CPU SIFT under known
# homographies, on real images (default: three Brighton Beach originals).
#   tools/bench/sift_vs_colmap.sh [build] [IMAGE...]
set -euo pipefail
build=${1:-build}; shift || true
images=("$@")
if ((${#images[@]} == 0)); then
  images=(../shared/data/brighton_beach/images/DJI_00{18,24,31}.JPG)
fi
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$build/tools/bench/obsfm_bench_sift_homography" --make "$dir" "${images[@]}"
QT_QPA_PLATFORM=offscreen colmap feature_extractor --database_path "$dir/colmap.db" \
  --image_path "$dir/images" --SiftExtraction.use_gpu 0 > "$dir/colmap.log" 2>&1
"$build/tools/bench/obsfm_bench_sift_homography" --evaluate "$dir" "$dir/colmap.db"
