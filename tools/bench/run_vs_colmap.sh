#!/usr/bin/env bash
# `obsfm run` beside COLMAP 3.8 on the same images, one after the other on
# this machine, time per stage and per unit:
#   tools/bench/run_vs_colmap.sh [--colmap-pairs obsfm|spatial] [--build B]
#       [--threads N] [--max-image-size N] [--keep DIR] IMAGES [OBSFM_FLAG...]
# COLMAP runs feature_extractor, then matches either obsfm's own pair list
# (matches_importer, the default: both match the same pairs) or the pairs
# it chooses itself as its users run it on a GNSS block (spatial_matcher,
# its defaults: 50 neighbours within 100 m of the GNSS positions, from the
# images' EXIF or from the POS file given to obsfm with --pos), then
# mapper, CPU only, with the same threads and detection size. Prints a
# table: extraction (s an image), matching and verification (s a pair),
# mapping, images oriented, whole run.
set -euo pipefail
colmap_pairs=obsfm
if [[ ${1:-} == --colmap-pairs ]]; then colmap_pairs=$2; shift 2; fi
[[ $colmap_pairs == obsfm || $colmap_pairs == spatial ]] ||
  { echo "error: --colmap-pairs takes obsfm or spatial" >&2; exit 2; }
source "$(dirname "$0")/peer_bench_args.sh"
# With --colmap-pairs spatial, images without EXIF GPS get their GNSS prior
# from the POS file given to obsfm (--pos F; its header names the columns).
# COLMAP 3.8 keeps it as (latitude, longitude, altitude) in prior_tx,
# prior_ty, prior_tz. `pos_priors F` checks F; `pos_priors F DB` writes it.
pos=""
if [[ $colmap_pairs == spatial ]]; then
  for ((i = 1; i < $#; ++i)); do
    [[ ${!i} == --pos ]] && { j=$((i + 1)); pos=${!j}; }
  done
fi
pos_priors() {
  python3 - "$@" <<'EOF'
import csv, sqlite3, sys
path = sys.argv[1]
priors = []
try:
    with open(path, newline="") as f:
        rows = csv.DictReader(f)
        for row in rows:
            try:
                priors.append(tuple(float(row[k]) for k in ("lat", "lon", "alt"))
                              + (row["image"],))
            except (KeyError, TypeError, ValueError) as e:
                sys.exit(f"error: {path}:{rows.line_num}: needs numeric lat, "
                         f"lon, alt and an image column ({type(e).__name__}: {e})")
except OSError as e:
    sys.exit(f"error: {path}: {e.strerror}")
if len(sys.argv) > 2:
    db = sqlite3.connect(sys.argv[2])
    db.executemany("update images set prior_tx=?, prior_ty=?, prior_tz=? "
                   "where name=?", priors)
    db.commit()
    missing = db.execute("select count(*) from images where prior_tx is null "
                         "or prior_tx != prior_tx").fetchone()[0]
    if missing:
        print(f"warning: {missing} images have no GNSS prior (no EXIF GPS and "
              f"not in {path}): COLMAP's spatial_matcher gives them no pairs",
              file=sys.stderr)
EOF
}
[[ -z $pos ]] || pos_priors "$pos"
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
if [[ $colmap_pairs == obsfm ]]; then
  colmap matches_importer --database_path "$dir/colmap.db" --match_type pairs \
    --match_list_path "$dir/obsfm/pairs/pairs.txt" --SiftMatching.use_gpu 0 \
    --SiftMatching.num_threads "$threads" > "$dir/colmap_match.log" 2>&1
else
  [[ -z $pos ]] || pos_priors "$pos" "$dir/colmap.db"
  colmap spatial_matcher --database_path "$dir/colmap.db" \
    --SiftMatching.use_gpu 0 --SiftMatching.num_threads "$threads" \
    > "$dir/colmap_match.log" 2>&1
fi
t2=$(now)
colmap_pairs_matched=$(sqlite3 "$dir/colmap.db" "select count(*) from matches")
colmap mapper --database_path "$dir/colmap.db" --image_path "$images" \
  --output_path "$dir/colmap_sparse" --Mapper.num_threads "$threads" \
  > "$dir/colmap_map.log" 2>&1
t3=$(now)
colmap model_analyzer --path "$dir/colmap_sparse/0" > "$dir/colmap_model.log" 2>&1 || true
colmap_oriented=$(sed -n 's/.*Registered images: \([0-9]*\).*/\1/p' "$dir/colmap_model.log" | head -1)
colmap_error=$(sed -n 's/.*Mean reprojection error: \([0-9.]*\).*/\1/p' "$dir/colmap_model.log" | head -1)

python3 - "$dir/obsfm/summary.json" "$n" "$pairs" "$obsfm_total" \
  "$t0" "$t1" "$t2" "$t3" "${colmap_oriented:-?}" "${colmap_error:-?}" \
  "$colmap_pairs" "$colmap_pairs_matched" <<'EOF'
import json, sys
summary = json.load(open(sys.argv[1]))
n, pairs = int(sys.argv[2]), int(sys.argv[3])
total = float(sys.argv[4])
t0, t1, t2, t3 = map(float, sys.argv[5:9])
mode, colmap_pairs = sys.argv[11], int(sys.argv[12])
t = summary.get("timings_s", {})
ours = {"extraction": t.get("extract", 0), "matching": t.get("match", 0),
        "mapping": t.get("map", 0)}
theirs = {"extraction": t1 - t0, "matching": t2 - t1, "mapping": t3 - t2}
counts = {"extraction": (n, n), "matching": (pairs, colmap_pairs),
          "mapping": (1, 1)}
units = {"extraction": "an image", "matching": "a pair", "mapping": ""}
if mode == "obsfm":
    print(f"{n} images, {pairs} pairs (obsfm's selection, matched by both)")
else:
    print(f"{n} images; pairs matched: obsfm {pairs} (its selection), "
          f"COLMAP {colmap_pairs} (spatial_matcher)")
print(f"| stage | obsfm | COLMAP 3.8 | ratio |")
print(f"| --- | --- | --- | --- |")
for stage in ("extraction", "matching", "mapping"):
    unit, (ca, cb) = units[stage], counts[stage]
    a, b = ours[stage], theirs[stage]
    per = (f" ({a / ca:.3f} s {unit})", f" ({b / cb:.3f} s {unit})") if unit else ("", "")
    print(f"| {stage} | {a:.1f} s{per[0]} | {b:.1f} s{per[1]} | {b / max(a, 1e-9):.1f}x |")
print(f"| images oriented | {summary.get('images_oriented', '?')} | {sys.argv[9]} | |")
print(f"| reprojection error | {summary.get('reprojection_rmse_px', 0):.3f} px RMSE | {sys.argv[10]} px mean | |")
print(f"| whole run | {total:.1f} s | {t3 - t0:.1f} s | {(t3 - t0) / total:.1f}x |")
EOF
