#!/usr/bin/env bash
# Makes the small copies of the Brighton Beach images under tests/data/ that
# the tests use (a clone of the repository has no ../shared). Each image is
# downscaled to 640x360 and keeps all its EXIF and XMP (DJI drone-dji tags).
# Needs imagemagick and exiftool (libimage-exiftool-perl); run once, by hand.
set -euo pipefail
cd "$(dirname "$0")/.."
src=${1:-../shared/data/brighton_beach}
dst=tests/data/brighton_beach
mkdir -p "$dst/images"
cp "$src/LICENSE" "$dst/LICENSE"
for f in "$src"/images/*.JPG; do
  out="$dst/images/$(basename "$f")"
  convert-im6.q16 "$f" -resize 640x360 -quality 88 -strip "$out"
  exiftool -q -overwrite_original -tagsFromFile "$f" -all:all \
    -ThumbnailImage= -PreviewImage= "$out"
done
