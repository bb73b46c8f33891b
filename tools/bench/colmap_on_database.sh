#!/usr/bin/env bash
# COLMAP 3.8's mapper beside obsfm's map on one database obsfm wrote (e.g. a
# workspace's database.db): images oriented, points, mean track length,
# reprojection error and time of each, in one run on one machine.
#   tools/bench/colmap_on_database.sh DATABASE IMAGES WORKDIR [obsfm map flags...]
# COLMAP gets its own copy with every FULL_OPENCV camera rewritten to
# SIMPLE_RADIAL (f, cx, cy, k1): given FULL_OPENCV it refines all twelve
# parameters and falls apart on sparse pair sets. obsfm maps with
# --no-repair, so that both see the same pairs.
# OBSFM_BIN: the obsfm binary (default build/obsfm).
set -euo pipefail
if [ $# -lt 3 ] || [ ! -f "$1" ] || [ ! -d "$2" ]; then
  echo "usage: $0 DATABASE IMAGES WORKDIR [obsfm map flags...]" >&2
  echo "  (DATABASE an existing file, IMAGES an existing folder)" >&2
  exit 2
fi
database=$(realpath "$1") images=$(realpath "$2") work=$(realpath -m "$3")
shift 3
cd "$(dirname "$0")/../.."
rm -rf "$work" && mkdir -p "$work/colmap" "$work/obsfm"
cp "$database" "$work/colmap.db"
cp "$database" "$work/obsfm/database.db"
python3 - "$work/colmap.db" <<'PY'
import sqlite3, struct, sys
db = sqlite3.connect(sys.argv[1])
rows = db.execute("SELECT camera_id, model, params FROM cameras").fetchall()
for camera_id, model, params in rows:
    p = struct.unpack("%dd" % (len(params) // 8), params)
    if model == 6:  # FULL_OPENCV: fx fy cx cy k1 k2 p1 p2 k3 k4 k5 k6
        simple = struct.pack("4d", (p[0] + p[1]) / 2, p[2], p[3], p[4])
        db.execute("UPDATE cameras SET model = 2, params = ? WHERE camera_id = ?",
                   (simple, camera_id))
db.commit()
PY

start=$(date +%s.%N)
QT_QPA_PLATFORM=offscreen colmap mapper --database_path "$work/colmap.db" \
  --image_path "$images" --output_path "$work/colmap" > "$work/colmap.log" 2>&1
colmap_s=$(echo "$(date +%s.%N) - $start" | bc)
start=$(date +%s.%N)
"${OBSFM_BIN:-build/obsfm}" -v 0 map --no-repair \
  --database "$work/obsfm/database.db" --images "$images" --out "$work/obsfm" \
  "$@" > "$work/obsfm.log" 2>&1
obsfm_s=$(echo "$(date +%s.%N) - $start" | bc)

echo "colmap mapper: ${colmap_s} s"
for model in "$work"/colmap/*/; do
  QT_QPA_PLATFORM=offscreen colmap model_analyzer --path "$model" 2>&1 |
    grep -E "Registered images|Points|Mean track length|Mean reprojection" |
    sed "s|^|  $(basename "$model"): |"
done
echo "obsfm map: ${obsfm_s} s"
python3 - "$work/obsfm/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
print("  images %d of %d, points %d, mean track length %.2f, reprojection "
      "RMSE %.3f px, models %d" % (s["images_oriented"], s["images_total"],
      s["points"], s["mean_track_length"], s["reprojection_rmse_px"],
      len(s["models"])))
PY
