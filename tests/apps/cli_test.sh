#!/usr/bin/env bash
# Behaviour of the command-line tools, one case per CTest test:
#   cli_test.sh CASE BUILD_DIR SOURCE_DIR
set -uo pipefail
case_name="$1"; build="$2"; source="$3"
localize="$build/apps/localize/glvl-localize"
data="$source/data/brighton"
work="$(mktemp -d)"; trap 'rm -rf "$work"' EXIT

fail() { echo "FAIL: $*"; exit 1; }
# expect CODE PATTERN COMMAND...: runs COMMAND, checks its exit code and that its output
# (stdout and stderr) matches the extended regular expression PATTERN.
expect() {
  local code="$1" pattern="$2"; shift 2
  local output status
  output="$("$@" 2>&1)"; status=$?
  echo "$output" | tail -n 30
  [ "$status" -eq "$code" ] || fail "exit code $status, expected $code: $*"
  grep -Eq -- "$pattern" <<< "$output" || fail "output does not match /$pattern/: $*"
}

case "$case_name" in
  help)
    expect 0 "Examples:" "$localize" --help
    expect 0 "glvl-localize run --map" "$localize" run --help
    expect 0 "--truth" "$localize" run --help
    expect 106 "required" "$localize" run --map x.tif
    ;;
  info)
    expect 0 "WGS 84 / UTM zone 15N \(EPSG:32615\)" "$localize" info --map "$data/map/odm_orthophoto.tif"
    expect 0 "resolution  0\.50[0-9]* m/px" "$localize" info --map "$data/map/odm_orthophoto.tif"
    # The tools' GDAL block cache: 512 MiB, unless GDAL_CACHEMAX says otherwise.
    expect 0 "gdal cache  512 MiB" "$localize" info --map "$data/map/odm_orthophoto.tif"
    GDAL_CACHEMAX=64 expect 0 "gdal cache  64 MiB" "$localize" info --map "$data/map/odm_orthophoto.tif"
    expect 2 "error: map '.*absent.tif': no such file" "$localize" info --map "$work/absent.tif"
    printf 'not a tiff' > "$work/corrupt.tif"
    expect 2 "corrupt.tif': not a readable raster" "$localize" info --map "$work/corrupt.tif"
    expect 2 "--map-corners '1,2,3': expected 4 numbers" "$localize" info --map "$data/map/odm_orthophoto.tif" --map-corners 1,2,3
    ;;
  info_turku)
    expect 0 "resolution  0\.13[0-9]* m/px" "$localize" info --map "$source/../shared/data/turku/tiles/map.csv"
    expect 0 "15 listed, 3 missing \(holes in the map\): sat_map_07.png, sat_map_09.png, sat_map_10.png" \
      "$localize" info --map "$source/../shared/data/turku/tiles/map.csv"
    ;;
  presets)
    expect 0 "^xfeat-lightglue +XFeat.*\[default\]" "$localize" presets
    expect 0 "^sift +VLAD retrieval" "$localize" presets
    expect 0 "orb-exhaustive" "$localize" presets
    expect 0 "detector:" "$localize" presets --show orb
    expect 2 "unknown preset 'nope'; presets: xfeat-lightglue, sift, orb" "$localize" presets --show nope
    ;;
  run_brighton)
    expect 0 "localized +1[0-9] " "$localize" run --map "$data/map/odm_orthophoto.tif" \
      --frames "$data/frames" --truth "$data/truth.csv" --camera "$data/camera.yaml" --output "$work/out"
    for file in fixes.csv track.geojson track.png config.yaml summary.json; do
      [ -s "$work/out/$file" ] || fail "missing $file"
    done
    [ "$(wc -l < "$work/out/fixes.csv")" -eq 19 ] || fail "fixes.csv should have 18 rows"
    head -1 "$work/out/fixes.csv" \
      | grep -q "^frame,lat,lon,heading_deg,sigma_m,pl_m,confidence,inliers,success,source,reason,map_lat,map_lon,map_sigma_m,map_status,time_s,error_m,map_error_m$" \
      || fail "fixes.csv header"
    for key in frames localized ale_m median_m p90_m within_5m_pct within_10m_pct within_sigma_pct \
        within_pl_pct false_fixes rejected median_time_s mean_time_s index_time_s; do
      grep -q "\"$key\":" "$work/out/summary.json" || fail "summary.json lacks $key"
    done
    # The resolved config reproduces the run exactly.
    expect 0 "localized" "$localize" run --map "$data/map/odm_orthophoto.tif" --frames "$data/frames" \
      --camera "$data/camera.yaml" --config "$work/out/config.yaml" --output "$work/again"
    diff <(cut -d, -f1-9 "$work/out/fixes.csv") <(cut -d, -f1-9 "$work/again/fixes.csv") \
      || fail "a run from the written config.yaml differs"
    # The map's stated accuracy is in every sigma_m (>= 3 m), and a strict threshold turns fits
    # into "no fix" with the reason, keeping their confidence.
    expect 0 "localized" "$localize" run --map "$data/map/odm_orthophoto.tif" --frames "$data/frames" \
      --camera "$data/camera.yaml" --map-accuracy 3 --min-confidence 0.99999 --output "$work/strict"
    grep -q "not trusted: confidence 0\.[0-9]* < 1\.00 (integrity.min_confidence)" "$work/strict/fixes.csv" \
      || fail "a fit below --min-confidence should say why"
    awk -F, 'NR > 1 && $9 == 1 && $5 < 3 { bad = 1 } END { exit bad }' "$work/strict/fixes.csv" \
      || fail "--map-accuracy 3 should put every sigma_m at 3 m or more"
    grep -q "^map:$" "$work/strict/config.yaml" && grep -q "accuracy_m: 3" "$work/strict/config.yaml" \
      || fail "config.yaml should record map.accuracy_m"
    # A prior 50 km away: no patch to search, every frame says so; a bad prior is an error.
    expect 0 "no fix  DJI_0031.JPG: the prior 47.3, -92 \(radius 500 m\) reaches no patch" \
      "$localize" run --map "$data/map/odm_orthophoto.tif" --frames "$data/frames" \
      --prior 47.3,-92,500 --output "$work/far"
    expect 2 "--prior '47.3,x': 'x' is not a number" "$localize" run \
      --map "$data/map/odm_orthophoto.tif" --frames "$data/frames" --prior 47.3,x --output "$work/o7"
    expect 105 "min-confidence: Value 2 not in range" "$localize" run --map "$data/map/odm_orthophoto.tif" \
      --frames "$data/frames" --min-confidence 2 --output "$work/o6"
    ;;
  run_announce)
    # Before an index build, what it will do; none when the index file is loaded.
    expect 0 "building the patch index: 1 patch of 150 m over 0.01 km2 \(212 x 212 px at 0.5 m/px\), features detected in 1 cell and the patches described; about .* \(from 1 cell read ahead\)" \
      "$localize" run --map "$data/map/odm_orthophoto.tif" --frames "$data/frames" --preset sift \
      --index "$work/map.idx" --output "$work/o1"
    output="$("$localize" run --map "$data/map/odm_orthophoto.tif" --frames "$data/frames" \
      --preset sift --index "$work/map.idx" --output "$work/o2" 2>&1)"
    grep -q "building the patch index" <<< "$output" && fail "announced a build for a loaded index"
    grep -q "index loaded from" <<< "$output" || fail "the index was not loaded"
    ;;
  index_shards|index_dask)
    # A sharded build (shards built apart, then merged) is the whole build's index: the files
    # differ only in the build's seconds (one double), and runs on them give the same fixes.
    # 50 m patches: brighton's orthophoto is 9 feature cells, 3 per shard.
    printf 'preset: sift\nindex: {tiling: {size: 50, stride: 25}}\n' > "$work/fine.yaml"
    args=(--map "$data/map/odm_orthophoto.tif" --config "$work/fine.yaml")
    expect 0 "index built in" "$localize" index "${args[@]}" --index "$work/whole.idx"
    expect 0 "index up to date in" "$localize" index "${args[@]}" --index "$work/whole.idx"
    if [ "$case_name" = index_shards ]; then
      for shard in 2 0 1; do
        expect 0 "shard $shard of 3 written to .*sharded.idx.shard-$shard-of-3" \
          "$localize" index "${args[@]}" --index "$work/sharded.idx" --shard "$shard/3"
      done
      expect 0 "3 shards merged into .*sharded.idx$" "$localize" index "${args[@]}" \
        --index "$work/sharded.idx" --merge 3 --keep-shards
      [ -e "$work/sharded.idx.shard-0-of-3" ] || fail "--keep-shards did not keep the shard files"
      expect 2 "--merge 4: shard 0, 1, 2, 3 of 4 not built \(no .*sharded.idx.shard-0-of-4\); build it with --shard 0/4" \
        "$localize" index "${args[@]}" --index "$work/sharded.idx" --merge 4
      expect 2 "--shard '3/3': expected I/N with 0 <= I < N" \
        "$localize" index "${args[@]}" --index "$work/x.idx" --shard 3/3
      expect 2 "shard '.*sharded.idx.shard-0-of-3' was built for another map or configuration: the index has 'tiling: 50 25 m', this run 'tiling: 150 75 m'" \
        "$localize" index --map "$data/map/odm_orthophoto.tif" --preset sift --index "$work/sharded.idx" --merge 3
      expect 0 "3 shards merged into .*sharded.idx \(shard files removed\)" \
        "$localize" index "${args[@]}" --index "$work/sharded.idx" --merge 3
      [ ! -e "$work/sharded.idx.shard-0-of-3" ] || fail "the shard files were not removed"
    else
      /usr/bin/python3 -c "import dask.distributed" 2>/dev/null || { echo "SKIP: no Dask"; exit 77; }
      expect 0 "3 shards built and merged" "$source/apps/cluster/build_index.py" --shards 3 \
        --local-workers 2 -- "${args[@]}" --index "$work/sharded.idx"
      [ ! -e "$work/sharded.idx.shard-0-of-3" ] || fail "the shard files were not removed"
    fi
    differing=$(cmp -l "$work/whole.idx" "$work/sharded.idx" | wc -l)
    [ "$(stat -c %s "$work/whole.idx")" = "$(stat -c %s "$work/sharded.idx")" ] || fail "sizes differ"
    [ "$differing" -le 8 ] || fail "$differing bytes differ"
    for idx in whole sharded; do
      expect 0 "outputs in" "$localize" run "${args[@]}" --frames "$data/frames" --no-tracking \
        --index "$work/$idx.idx" --output "$work/$idx"
      cut -d, -f1-15 "$work/$idx/fixes.csv" > "$work/$idx.csv"  # all but time_s
    done
    cmp "$work/whole.csv" "$work/sharded.csv" || fail "the fixes differ"
    grep -q ",1,map," "$work/whole.csv" || fail "no frame was localized"
    ;;
  run_bad_frames)
    mkdir -p "$work/frames"
    cp "$data/frames/DJI_0031.JPG" "$work/frames/"
    printf 'garbage' > "$work/frames/broken.jpg"
    head -c 2000 "$data/frames/DJI_0032.JPG" > "$work/frames/truncated.jpg"
    expect 0 "no fix  broken.jpg: cannot read the image" "$localize" run --map "$data/map/odm_orthophoto.tif" \
      --frames "$work/frames" --output "$work/out" --no-tracking
    grep -q "^DJI_0031.JPG,[0-9.-]*,[0-9.-]*,.*,1,map," "$work/out/fixes.csv" || fail "DJI_0031 should be localized"
    grep -q "^broken.jpg,,,,,,,,0,none,cannot read" "$work/out/fixes.csv" || fail "broken.jpg should have no fix"
    grep -q "^truncated.jpg," "$work/out/fixes.csv" || fail "truncated.jpg should have a row"
    # Tracked (the default), the track started on DJI_0031 guesses where the unreadable frames are.
    expect 0 "predicted  broken.jpg: cannot read the image" "$localize" run \
      --map "$data/map/odm_orthophoto.tif" --frames "$work/frames" --output "$work/tracked"
    grep -q "^broken.jpg,[0-9.-]*,[0-9.-]*,.*,1,predicted,,,,,cannot read the image" \
      "$work/tracked/fixes.csv" || fail "broken.jpg should be predicted by the track"
    ;;
  run_bad_input)
    printf 'frame,rel_alt_m\nDJI_0031.JPG,high\n' > "$work/meta.csv"
    expect 2 "meta.csv:2: column 'rel_alt_m' = 'high' is not a number" "$localize" run \
      --map "$data/map/odm_orthophoto.tif" --frames "$data/frames" --meta "$work/meta.csv" --output "$work/o1"
    printf 'detector:\n  name: sift\n  max_feature: 10\n' > "$work/bad.yaml"
    expect 2 "bad.yaml.*detector: unknown key 'max_feature'; known keys:" "$localize" run \
      --map "$data/map/odm_orthophoto.tif" --frames "$data/frames" --config "$work/bad.yaml" --output "$work/o2"
    expect 2 "unknown preset 'nope'" "$localize" run --map "$data/map/odm_orthophoto.tif" \
      --frames "$data/frames" --preset nope --output "$work/o3"
    expect 2 "frames folder '.*nowhere' is not a folder" "$localize" run --map "$data/map/odm_orthophoto.tif" \
      --frames "$work/nowhere" --output "$work/o4"
    : > "$work/a_file"
    expect 2 "cannot create the output folder '.*a_file/out': Not a directory" "$localize" run \
      --map "$data/map/odm_orthophoto.tif" --frames "$data/frames" --output "$work/a_file/out"
    printf 'frame,x\n' > "$work/truth.csv"
    expect 2 "truth.csv: no column lat or latitude" "$localize" run --map "$data/map/odm_orthophoto.tif" \
      --frames "$data/frames" --truth "$work/truth.csv" --output "$work/o5"
    ;;
  run_deterministic)
    # The same frames, config and seed give the same fixes.csv (but for the wall-clock times)
    # whatever the thread count: OpenCV's parallel loops on 1 thread, then on 3 (more than the
    # machine's 2 cores). Tracked (the default), the default preset's learned plugins included.
    for threads in 1 3; do
      expect 0 "localized +1[0-9] " "$localize" run --threads $threads \
        --map "$data/map/odm_orthophoto.tif" --frames "$data/frames" --camera "$data/camera.yaml" \
        --truth "$data/truth_centre.csv" --output "$work/threads-$threads"
      # Every column but time_s (reasons hold commas: read as CSV).
      python3 -c 'import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
for row in rows: row.pop("time_s")
print(rows)' "$work/threads-$threads/fixes.csv" > "$work/fixes-$threads.txt"
    done
    [ -s "$work/fixes-1.txt" ] || fail "fixes.csv not read"
    cmp "$work/fixes-1.txt" "$work/fixes-3.txt" || fail "fixes.csv differs between 1 and 3 threads"
    ;;
  bench_scenes)
    # The benchmark's scene file (bench/scenes.yaml) and its errors; glvl-bench --list resolves
    # the scenes without running them. Without the shared data the cross-date scenes (optional)
    # are left out and the others still listed.
    bench="$build/bench/glvl-bench"
    nodata=(--data "$work/no-shared-data" --work "$work/bench")
    expect 0 "^brighton:" "$bench" --list "${nodata[@]}"
    expect 0 "methods: \[sift, orb, sift-exhaustive, orb-exhaustive, naive-sift, naive-sift-flann, sift-no-altitude," \
      "$bench" --list "${nodata[@]}"
    expect 0 "map: $work/bench/maps/turku-1m-x64.tif" "$bench" --list "${nodata[@]}"
    expect 0 "^scale-1936x:" "$bench" --list "${nodata[@]}" --region
    "$bench" --list "${nodata[@]}" > "$work/list.yaml" 2>&1 || fail "--list without data"
    ! grep -Eq "^(xbd-santa-rosa|joplin|scale-1936x):" "$work/list.yaml" \
      || fail "listed a scene without its data"
    "$bench" --list "${nodata[@]}" --no-scaling > "$work/list.yaml" 2>&1 || fail "--no-scaling --list"
    ! grep -q "^scale-" "$work/list.yaml" || fail "--no-scaling listed a scaling scene"
    # The report of no rows reads bench/targets.yaml: its groups' scenes and methods named.
    expect 0 "wrote $work/results/t.md" "$bench" --report-only "${nodata[@]}" --results "$work/results" --date t
    grep -q "scaling (sift): time per frame grows < 2x when the map area grows 16x (scale-1x to scale-16x) | not measured" \
      "$work/results/t.md" || fail "the scaling target"
    grep -q "turku-1m: GLVL retrieval (dnn-glvl) recall@1 above the classical retriever's (sift) | not measured" \
      "$work/results/t.md" || fail "the learned target"
    # A scene file of one's own: a flight over the brighton map, and a composite scene of tiles
    # (t_2 without its source image is not one; t_4's source does not open, so it is left out).
    mkdir -p "$work/tiles"
    for tile in t_1 t_2 t_3 t_4; do cp "$data/map/odm_orthophoto.tif" "$work/tiles/${tile}_pre.tif"; done
    for tile in t_1 t_3; do cp "$data/map/odm_orthophoto.tif" "$work/tiles/${tile}_post.tif"; done
    printf 'not a tiff' > "$work/tiles/t_4_post.tif"
    cat > "$work/scenes.yaml" <<SCENES
flights:
  low:
    preset: realistic
    config: {seed: 3, flight: {altitude_min_m: 30, altitude_max_m: 35}}
  dense: {like: low, frames: sequential_frames, config: {camera: {width: 640, height: 480}}}
scenes:
  mini:
    description: \${flight_frames} frames over brighton
    map: \${root}/data/brighton/map/odm_orthophoto.tif
    flight:
      recipe: low
      dir: mini
      source: \${root}/data/brighton/map/odm_orthophoto.tif
      gnss_first_frame: {sigma_m: 4, east_m: 3}
    methods: [sift]
  tiled:
    description: \${parts} of \${tiles} tiles\${skipped}
    skipped_note: ' (left out: \${skipped_tiles})'
    tiles: {dir: '$work/tiles', map_suffix: _pre.tif, source_suffix: _post.tif}
    part: {index_key: 'tile-\${part}'}
    flight: {recipe: dense, dir: 'tiled/\${tile}', frames_factor: 2}
    methods: [sift, orb]
  first:
    like: tiled
    description: \${parts} tile, \${flight_frames} frames
    tiles: {dir: '', of: tiled, first: 1}
    flight: {dir: 'first/\${part}'}
  mosaic:
    like: mini
    description: mini's frames on 2 x 2 copies of its map
    copies: 4
    map: $work/own/maps/mini-x4.tif
    map_from: {name: mosaic, from: '\${root}/data/brighton/map/odm_orthophoto.tif'}
    index_key: mini-x4
SCENES
    own=(--scenes "$work/scenes.yaml" --work "$work/own" --frames 2 --sequential-frames 1)
    expect 0 "" "$bench" "${own[@]}" --child-prepare
    [ "$(ls "$work/own/sim/mini/frames" | wc -l)" -eq 2 ] || fail "mini: expected 2 frames"
    [ "$(ls "$work/own/sim/tiled/t_3/frames" | wc -l)" -eq 2 ] || fail "tiled: expected 2 frames"
    grep -q "not a readable raster" "$work/own/sim/tiled/t_4/skipped.txt" || fail "t_4: skipped.txt"
    # The first frame's GNSS fix: 3 m east of the camera, sigma 4 m; none for the second.
    python3 - "$work/own/sim/mini" <<'PY' || fail "meta-gnss.csv"
import csv, math, sys
truth = list(csv.DictReader(open(sys.argv[1] + "/truth.csv")))
meta = list(csv.DictReader(open(sys.argv[1] + "/meta-gnss.csv")))
lat, lon = float(truth[0]["cam_lat"]), float(truth[0]["cam_lon"])
east = (float(meta[0]["prior_lon"]) - lon) * 111320 * math.cos(math.radians(lat))
north = (float(meta[0]["prior_lat"]) - lat) * 110540
assert abs(east - 3) < 0.05 and abs(north) < 0.05, (east, north)
assert meta[0]["prior_sigma_m"] == "4" and meta[1]["prior_lat"] == "", meta
PY
    "$bench" "${own[@]}" --list > "$work/own.yaml" 2>/dev/null || fail "--list of the scene file"
    python3 - "$work/own.yaml" "$work/own" <<'PY' || fail "the listed scenes"
import sys, yaml
scenes, own = yaml.safe_load(open(sys.argv[1])), sys.argv[2]
assert list(scenes) == ["mini", "tiled", "first", "mosaic"], list(scenes)
assert scenes["mini"]["description"] == "2 frames over brighton", scenes["mini"]
assert scenes["mini"]["meta"] == own + "/sim/mini/meta-gnss.csv", scenes["mini"]
tiled = scenes["tiled"]
assert tiled["description"] == "2 of 3 tiles (left out: 4)", tiled["description"]
assert list(tiled["parts"]) == [1, 3], tiled["parts"]
assert tiled["parts"][3]["index_key"] == "tile-3" and tiled["parts"][3]["simulated"]
assert tiled["parts"][3]["map"].endswith("/tiles/t_3_pre.tif"), tiled["parts"][3]
assert tiled["methods"] == ["sift", "orb"]
first = scenes["first"]
assert first["description"] == "1 tile, 2 frames", first["description"]
assert list(first["parts"]) == [1] and first["parts"][1]["frames"] == own + "/sim/first/1/frames"
PY
    # --dump-retrieval: the row that runs writes its retrieval stage (the mosaic's 4 patches); the
    # ranking it records is the dumped queries' dot products with the dumped patch rows, best first.
    expect 0 "mosaic / sift: the retrieval of 2 frames written to $work/dump/mosaic-sift" \
      "$bench" "${own[@]}" --only 'mosaic:sift$' --results "$work/own-results" \
      --dump-retrieval "$work/dump"
    /usr/bin/python3 - "$work/dump/mosaic-sift" <<'PY' || fail "the retrieval dump"
import json, sys
import numpy as np
folder = sys.argv[1]
info = json.load(open(folder + "/frames.json"))
patches, queries = np.load(folder + "/patches.npy"), np.load(folder + "/queries.npy")
assert info["row"] == "mosaic / sift" and not info["reduced"] and info["shortlist"] == 0, info
assert info["patches"] == 4 and patches.dtype == np.float32, info
assert patches.shape == (4, info["dims"]) and queries.shape == (2, info["dims"]), patches.shape
assert [f["name"] for f in info["frames"]] == ["frame_0000.jpg", "frame_0001.jpg"], info["frames"]
for query, frame in zip(queries, info["frames"]):
    ranked, scores = frame["ranked"], np.array(frame["scores"])
    assert np.any(query) and frame["truth_patches"] and sorted(ranked) == list(range(4)), frame
    assert np.all(np.diff(scores) <= 0), frame
    assert np.allclose(patches[ranked] @ query, scores, atol=1e-5), (patches @ query, scores)
PY
    # Errors name the file, the scene and the key.
    bad() {  # bad PATTERN YAML: glvl-bench --list on a scene file holding YAML fails with PATTERN
      printf '%s\n' "$2" > "$work/bad.yaml"
      expect 2 "$1" "$bench" --list --scenes "$work/bad.yaml" --work "$work/own"
    }
    bad "bad.yaml: scenes.a: unknown key 'methds'; known keys: " "scenes: {a: {methds: [sift]}}"
    bad "bad.yaml: scenes.a.methods: unknown method 'sfit'" "scenes: {a: {methods: [sfit]}}"
    bad "bad.yaml: scenes.a.map: unknown variable \\$\\{nope\\} in '\\$\\{nope\\}/x.tif'; known: data, root, sim, work" \
      "scenes: {a: {map: '\${nope}/x.tif', methods: [sift]}}"
    bad "bad.yaml: scenes: 'a' is like itself: a -> b -> a" "scenes: {a: {like: b}, b: {like: a}}"
    bad "bad.yaml: scenes: unknown scene 'c' \(like of a\)" "scenes: {a: {like: c}}"
    bad "bad.yaml: flights: unknown flight recipe 'nope'" "scenes: {a: {flight: {recipe: nope, dir: d}}}"
    bad "bad.yaml: scenes.a.needs names 'gpu', must be among crossdate, scaling, region" \
      "scenes: {a: {needs: [gpu]}}"
    bad "bad.yaml: scenes.a.map_from.name = 'blur', must be one of degrade, mosaic" \
      "scenes: {a: {map_from: {name: blur, from: x}}}"
    bad "bad.yaml: scenes.a.flight: flight.frames = 'many', must be one of frames, crossdate_tile_frames," \
      "{flights: {x: {}}, scenes: {a: {flight: {recipe: x, dir: d, frames: many}}}}"
    bad "bad.yaml: scenes.a.flight: flight.preset = 'calm', must be one of " \
      "{flights: {x: {preset: calm}}, scenes: {a: {flight: {recipe: x, dir: d}}}}"
    bad "bad.yaml: scenes.a.flight: flight.config.flight.frames = set, must be left out" \
      "{flights: {x: {config: {flight: {frames: 3}}}}, scenes: {a: {flight: {recipe: x, dir: d}}}}"
    bad "bad.yaml: flights.y: unknown key 'frame'" \
      "{flights: {x: {}, y: {frame: 3}}, scenes: {a: {flight: {recipe: x, dir: d}}}}"
    bad "bad.yaml: scenes.a.part: only with tiles" "scenes: {a: {part: {index_key: k}}}"
    bad "bad.yaml: scenes.a.frames: not with a flight" \
      "{flights: {x: {}}, scenes: {a: {frames: f, flight: {recipe: x, dir: d}}}}"
    bad "bad.yaml: scenes.a.tiles: needs a flight" "scenes: {a: {tiles: {dir: t, map_suffix: .tif}}}"
    bad "bad.yaml: scenes.a.flight.dir = 'd': must name \\$\\{tile\\} or \\$\\{part\\}" \
      "{flights: {x: {}}, scenes: {a: {tiles: {dir: t, map_suffix: .tif}, flight: {recipe: x, dir: d}}}}"
    bad "bad.yaml: scenes.a.part: unknown key 'map'" \
      "{flights: {x: {}}, scenes: {a: {tiles: {dir: t, map_suffix: .tif}, part: {map: m}, flight: {recipe: x, dir: '\${tile}'}}}}"
    bad "bad.yaml: scenes.b.tiles.of: 'a' is not an earlier scene with tiles" \
      "{flights: {x: {}}, scenes: {a: {map: m}, b: {tiles: {of: a}, flight: {recipe: x, dir: '\${part}'}}}}"
    bad "bad.yaml: scenes.a.tiles: no <tile>.tif with its <tile>_b.tif in '/nowhere'" \
      "{flights: {x: {}}, scenes: {a: {tiles: {dir: /nowhere, map_suffix: .tif, source_suffix: _b.tif}, flight: {recipe: x, dir: '\${tile}'}}}}"
    bad "bad.yaml: unknown key 'scene'" "scene: {a: {}}"
    # A cached row is taken while its scene is as it was, and run again once the scene changes.
    row=("$bench" "${own[@]}" --reuse --only 'mini:sift$' --results "$work/results" --date r)
    expect 0 "\] mini:sift$" "${row[@]}"
    expect 0 "\] mini:sift: from the cache" "${row[@]}"
    sed -i 's/seed: 3,/seed: 4,/' "$work/scenes.yaml"
    expect 0 "\] mini:sift$" "${row[@]}"
    ;;
  *)
    fail "unknown case $case_name"
    ;;
esac
echo "PASS: $case_name"
