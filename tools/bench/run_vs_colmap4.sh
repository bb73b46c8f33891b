#!/usr/bin/env bash
# `obsfm run` beside COLMAP 4.1.1 (`colmap4`) on the same images, one after
# the other on this machine, time per stage and per unit:
#   tools/bench/run_vs_colmap4.sh [--build B] [--threads N]
#       [--max-image-size N] [--keep DIR] IMAGES [OBSFM_FLAG...]
# obsfm writes COLMAP 4's schema (--database-schema 4). COLMAP runs
# feature_extractor, matches_importer on obsfm's own pair list (so both
# match the same pairs), then global_mapper and mapper, each on a copy of
# its matched database, CPU only, with the same threads and detection size.
# Then obsfm maps COLMAP's database (`obsfm map`). Prints a table.
set -euo pipefail
source "$(dirname "$0")/peer_bench_args.sh"
command -v colmap4 > /dev/null || { echo "error: colmap4 is not on PATH (../shared/peers/colmap-4.1.1/install.sh)" >&2; exit 1; }
c4() { colmap4 "$@" --log_target stderr; }

rm -rf "$dir/obsfm"
start=$(now)
"$build/obsfm" run --images "$images" --out "$dir/obsfm" --threads "$threads" \
  --max-image-size "$size" --progress 0 --database-schema 4 "$@" \
  > "$dir/obsfm.log" 2>&1 || { tail -20 "$dir/obsfm.log"; exit 1; }
obsfm_total=$(python3 -c "print($(now) - $start)")
pairs=$(grep -c . "$dir/obsfm/pairs/pairs.txt")

rm -rf "$dir/colmap"*
mkdir -p "$dir/colmap_global" "$dir/colmap_mapper"
t0=$(now)
c4 feature_extractor --database_path "$dir/colmap.db" --image_path "$images" \
  --FeatureExtraction.use_gpu 0 --FeatureExtraction.num_threads "$threads" \
  --FeatureExtraction.max_image_size "$size" > "$dir/colmap_extract.log" 2>&1
t1=$(now)
c4 matches_importer --database_path "$dir/colmap.db" --match_type pairs \
  --match_list_path "$dir/obsfm/pairs/pairs.txt" --FeatureMatching.use_gpu 0 \
  --FeatureMatching.num_threads "$threads" > "$dir/colmap_match.log" 2>&1
t2=$(now)
cp "$dir/colmap.db" "$dir/colmap_global.db"
cp "$dir/colmap.db" "$dir/colmap_mapper.db"
cp "$dir/colmap.db" "$dir/obsfm_on_colmap.db"
c4 global_mapper --database_path "$dir/colmap_global.db" --image_path "$images" \
  --output_path "$dir/colmap_global" --GlobalMapper.num_threads "$threads" \
  > "$dir/colmap_global.log" 2>&1
t3=$(now)
c4 mapper --database_path "$dir/colmap_mapper.db" --image_path "$images" \
  --output_path "$dir/colmap_mapper" --Mapper.num_threads "$threads" \
  > "$dir/colmap_mapper.log" 2>&1
t4=$(now)
"$build/obsfm" map --database "$dir/obsfm_on_colmap.db" --images "$images" \
  --out "$dir/obsfm_on_colmap" --threads "$threads" > "$dir/obsfm_on_colmap.log" 2>&1
t5=$(now)
analyze() {
  c4 model_analyzer --path "$1" 2>&1 | sed -n "s/.*$2: \([0-9.]*\).*/\1/p" | head -1
}
ga=$(analyze "$dir/colmap_global/0" "Registered images"); ge=$(analyze "$dir/colmap_global/0" "Mean reprojection error")
ma=$(analyze "$dir/colmap_mapper/0" "Registered images"); me=$(analyze "$dir/colmap_mapper/0" "Mean reprojection error")

python3 - "$dir" "$n" "$pairs" "$obsfm_total" "$t0" "$t1" "$t2" "$t3" "$t4" "$t5" \
  "${ga:-?}" "${ge:-?}" "${ma:-?}" "${me:-?}" <<'PY'
import json, sys
d = sys.argv[1]
n, pairs, total = int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
t0, t1, t2, t3, t4, t5 = map(float, sys.argv[5:11])
ga, ge, ma, me = sys.argv[11:15]
ours = json.load(open(f"{d}/obsfm/summary.json"))
on_colmap = json.load(open(f"{d}/obsfm_on_colmap/summary.json"))
t = ours.get("timings_s", {})
print(f"{n} images, {pairs} pairs (obsfm's selection, matched by both)")
print("| stage | obsfm | COLMAP 4.1.1 | ratio |")
print("| --- | --- | --- | --- |")
rows = [("extraction", t.get("extract", 0), t1 - t0, n, "an image"),
        ("matching + verification", t.get("match", 0), t2 - t1, pairs, "a pair")]
for name, a, b, count, unit in rows:
    print(f"| {name} | {a:.1f} s ({a / count:.3f} s {unit}) | {b:.1f} s ({b / count:.3f} s {unit}) | {b / max(a, 1e-9):.1f}x |")
m = t.get("map", 0)
print(f"| mapping | {m:.1f} s (map stage) | {t3 - t2:.1f} s (global_mapper), {t4 - t3:.1f} s (mapper) | {(t3 - t2) / max(m, 1e-9):.1f}x, {(t4 - t3) / max(m, 1e-9):.1f}x |")
print(f"| images oriented | {ours.get('images_oriented')}, {ours.get('reprojection_rmse_px', 0):.3f} px RMSE | global_mapper {ga}, {ge} px mean; mapper {ma}, {me} px mean | |")
print(f"| whole run | {total:.1f} s | {t3 - t0:.1f} s (global_mapper), {t2 - t0 + t4 - t3:.1f} s (mapper) | {(t3 - t0) / total:.1f}x |")
print(f"obsfm map on COLMAP 4.1.1's database: {on_colmap.get('images_oriented')} images, {on_colmap.get('reprojection_rmse_px', 0):.3f} px RMSE, {t5 - t4:.1f} s")
PY
