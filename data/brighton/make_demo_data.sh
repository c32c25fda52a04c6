#!/usr/bin/env bash
# Regenerates the demo copy of the brighton data from ../shared/data/brighton (or $1):
# frames downscaled to 800 px wide (JPEG quality 85) keeping their EXIF and DJI XMP tags,
# the orthophoto and truth.csv copied as they are.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
source="${1:-$here/../../../shared/data/brighton}"
mkdir -p "$here/frames" "$here/map"
for frame in "$source"/frames/*.JPG; do
  name="$(basename "$frame")"
  gdal_translate -q -of JPEG -outsize 800 0 -co QUALITY=85 "$frame" "$here/frames/$name" 2>/dev/null
  rm -f "$here/frames/$name.aux.xml"
  python3 "$here/copy_xmp.py" "$frame" "$here/frames/$name"
done
cp "$source/map/odm_orthophoto.tif" "$here/map/"
cp "$source/truth.csv" "$source/cameras.json" "$source/shots.geojson" "$source/LICENSE-frames" "$source/LICENSE-map" "$here/"
python3 "$here/make_centre_truth.py" "$here/shots.geojson" "$here/truth.csv" "$here/truth_centre.csv"
