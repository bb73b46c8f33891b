#!/usr/bin/env bash
# Makes the COLMAP 4.1.1 databases under tests/data/colmap4/ from the small
# Brighton copies (tests/data/brighton_beach/images), with `colmap4`
# (../shared/peers/colmap-4.1.1/install.sh):
#   brighton.db  DJI_0018..0023: feature_extractor (one camera, at most 400
#                SIFT features, the EXIF GPS as WGS84 pose priors), then
#                exhaustive_matcher;
#   rig.db       a two-camera rig: DJI_0018..0020 as a/f0..f2.jpg (the
#                reference camera) and DJI_0022..0024 as b/f0..f2.jpg,
#                feature_extractor (a camera per folder, at most 100
#                features), then rig_configurator with b's cam_from_rig given
#                (45 deg about y, translation 0.1 -0.2 0.05).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
src=$here/tests/data/brighton_beach/images
out=$here/tests/data/colmap4
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export QT_QPA_PLATFORM=offscreen
c4() { colmap4 "$@" --log_target stderr > "$tmp/log" 2>&1 || { cat "$tmp/log"; exit 1; }; }

mkdir -p "$tmp/b"
for i in 18 19 20 21 22 23; do cp "$src/DJI_00$i.JPG" "$tmp/b/"; done
rm -f "$out/brighton.db"
c4 feature_extractor --database_path "$out/brighton.db" --image_path "$tmp/b" \
  --ImageReader.single_camera 1 --SiftExtraction.max_num_features 400 \
  --FeatureExtraction.use_gpu 0 --FeatureExtraction.num_threads 1
c4 exhaustive_matcher --database_path "$out/brighton.db" \
  --FeatureMatching.use_gpu 0 --FeatureMatching.num_threads 1

mkdir -p "$tmp/r/a" "$tmp/r/b"
for k in 0 1 2; do
  cp "$src/DJI_00$((18 + k)).JPG" "$tmp/r/a/f$k.jpg"
  cp "$src/DJI_00$((22 + k)).JPG" "$tmp/r/b/f$k.jpg"
done
cat > "$tmp/rig.json" <<'JSON'
[{"cameras": [
  {"image_prefix": "a/", "ref_sensor": true},
  {"image_prefix": "b/",
   "cam_from_rig_rotation": [0.9238795325112867, 0.0, 0.3826834323650898, 0.0],
   "cam_from_rig_translation": [0.1, -0.2, 0.05]}]}]
JSON
rm -f "$out/rig.db"
c4 feature_extractor --database_path "$out/rig.db" --image_path "$tmp/r" \
  --ImageReader.single_camera_per_folder 1 \
  --SiftExtraction.max_num_features 100 --FeatureExtraction.use_gpu 0 \
  --FeatureExtraction.num_threads 1
c4 rig_configurator --database_path "$out/rig.db" --rig_config_path "$tmp/rig.json"
for db in brighton rig; do sqlite3 "$out/$db.db" VACUUM; done
ls -l "$out"
