#!/usr/bin/env bash
# `obsfm run` beside COLMAP 3.8 on the same images, one after the other on
# this machine, time per stage and per unit:
#   tools/bench/run_vs_colmap.sh [--build B] [--threads N]
#       [--max-image-size N] [--keep DIR] IMAGES [OBSFM_FLAG...]
# COLMAP runs feature_extractor, matches_importer on obsfm's own pair list
# (so both match the same pairs) and mapper, CPU only, with the same threads
# and detection size. Prints a table: extraction (s an image), matching and
# verification (s a pair), mapping, images oriented, whole run.
set -euo pipefail
source "$(dirname "$0")/peer_bench_args.sh"
command -v colmap > /dev/null || { echo "error: colmap (3.8) is not on PATH" >&2; exit 1; }
seconds() { python3 -c "print(f'{$2 - $1:.1f}')"; }

# obsfm: the stage times from its summary.
rm -rf "$dir/obsfm"
start=$(now)
"$build/obsfm" run --images "$images" --out "$dir/obsfm" --threads "$threads" \
  --max-image-size "$size" --progress 0 "$@" > "$dir/obsfm.log" 2>&1 ||
  { tail -20 "$dir/obsfm.log"; exit 1; }
obsfm_total=$(seconds "$start" "$(now)")
pairs=$(grep -c . "$dir/obsfm/pairs/pairs.txt")

# COLMAP 3.8 on the same images and pairs.
rm -f "$dir/colmap.db"
mkdir -p "$dir/colmap_sparse"
t0=$(now)
colmap feature_extractor --database_path "$dir/colmap.db" --image_path "$images" \
  --SiftExtraction.use_gpu 0 --SiftExtraction.num_threads "$threads" \
  --SiftExtraction.max_image_size "$size" > "$dir/colmap_extract.log" 2>&1
t1=$(now)
colmap matches_importer --database_path "$dir/colmap.db" --match_type pairs \
  --match_list_path "$dir/obsfm/pairs/pairs.txt" --SiftMatching.use_gpu 0 \
  --SiftMatching.num_threads "$threads" > "$dir/colmap_match.log" 2>&1
t2=$(now)
colmap mapper --database_path "$dir/colmap.db" --image_path "$images" \
  --output_path "$dir/colmap_sparse" --Mapper.num_threads "$threads" \
  > "$dir/colmap_map.log" 2>&1
t3=$(now)
colmap model_analyzer --path "$dir/colmap_sparse/0" > "$dir/colmap_model.log" 2>&1 || true
colmap_oriented=$(sed -n 's/.*Registered images: \([0-9]*\).*/\1/p' "$dir/colmap_model.log" | head -1)
colmap_error=$(sed -n 's/.*Mean reprojection error: \([0-9.]*\).*/\1/p' "$dir/colmap_model.log" | head -1)

python3 - "$dir/obsfm/summary.json" "$n" "$pairs" "$obsfm_total" \
  "$t0" "$t1" "$t2" "$t3" "${colmap_oriented:-?}" "${colmap_error:-?}" <<'EOF'
import json, sys
summary = json.load(open(sys.argv[1]))
n, pairs = int(sys.argv[2]), int(sys.argv[3])
total = float(sys.argv[4])
t0, t1, t2, t3 = map(float, sys.argv[5:9])
t = summary.get("timings_s", {})
ours = {"extraction": t.get("extract", 0), "matching": t.get("match", 0),
        "mapping": t.get("map", 0)}
theirs = {"extraction": t1 - t0, "matching": t2 - t1, "mapping": t3 - t2}
units = {"extraction": ("an image", n), "matching": ("a pair", pairs),
         "mapping": ("", 1)}
print(f"{n} images, {pairs} pairs (obsfm's selection, matched by both)")
print(f"| stage | obsfm | COLMAP 3.8 | ratio |")
print(f"| --- | --- | --- | --- |")
for stage in ("extraction", "matching", "mapping"):
    unit, count = units[stage]
    a, b = ours[stage], theirs[stage]
    per = (f" ({a / count:.3f} s {unit})", f" ({b / count:.3f} s {unit})") if unit else ("", "")
    print(f"| {stage} | {a:.1f} s{per[0]} | {b:.1f} s{per[1]} | {b / max(a, 1e-9):.1f}x |")
print(f"| images oriented | {summary.get('images_oriented', '?')} | {sys.argv[9]} | |")
print(f"| reprojection error | {summary.get('reprojection_rmse_px', 0):.3f} px RMSE | {sys.argv[10]} px mean | |")
print(f"| whole run | {total:.1f} s | {t3 - t0:.1f} s | {(t3 - t0) / total:.1f}x |")
EOF
