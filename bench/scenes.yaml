# The benchmark's scenes (glvl-bench, Scenes(); bench/scene_file.cc reads this file), in the
# order of the report. `glvl-bench --list` prints every scene as it resolves here, with the methods it runs;
# `glvl-bench --scenes FILE` runs another file of this form.
#
# Two sections:
#   flights  recipes for simulated flights (libglvl/simulation: a preset, then `config` merged
#            over it); `like: NAME` starts from another recipe of this section
#   scenes   a map and frames with ground truth; `like: NAME` starts from another scene (its
#            keys merged under this one's, block by block; a list, such as methods, replaced)
# A YAML anchor (&name) and alias (*name) share a value, as the cross-date scenes' methods do.
#
# A scene's keys (bench/bench.h, Scene, for what each is used for):
#   description, map_label  text for the results        map        the map searched
#   index_key   cache name of its index                 methods    the methods (bench/methods.yaml)
#   frames, truth, truth_alt, meta, camera    real frames: the files; a simulated scene has none
#   flight      a simulated scene: {recipe, dir, source, area_tiles, gnss_first_frame, config}
#               - recipe: the flights entry; dir: its folder under the simulated flights
#               - source: the image the frames are rendered from (another date than `map`)
#               - area_tiles: flight.area is these tiles' bounding box in `source` (a tile CSV)
#               - gnss_first_frame {sigma_m, east_m, south_m}: meta-gnss.csv, a GNSS fix for the
#                 first frame (the camera's true position moved east and south), none after
#               - config: merged over the recipe's (seed, frames, ...)
#   tiles       a composite scene, one part per tile, the parts' frames scored together:
#               {dir, map_suffix, source_suffix}: each <dir>/<tile><map_suffix> with a
#               <tile><source_suffix> beside it; or {of: SCENE, first: N}: the first N parts of
#               that scene that were simulated. A part's flight seed is the seed + its index; a
#               part whose flight cannot be simulated (no room for a footprint) is left out,
#               the reason in its folder's skipped.txt
#   part        a composite scene's keys for each part (map_label, index_key)
#   map_from    the map is written before the rows run (scene_maps.cc): {name: degrade, from,
#               map_degradation's keys} or {name: mosaic, from}: `copies` copies of `from`, the
#               original once with its own georeference, the others mirrored, rolled and graded
#   copies      the scaling study's copies (1, 4, 16, 64, 1936)
#   needs       the suite's parts the scene belongs to: crossdate (--no-crossdate drops it),
#               scaling (--no-scaling), region (only with --region)
#   cross_date, sequential, targeted (default true), map_accuracy_m (default -1: the library's)
#   optional    left out when its data is missing (the shared data has not got it): a scene
#               without its map or truth, a composite one without tiles or a simulated part
#
# A simulated scene's frames, truth, meta and camera are its flight's, and a composite scene's
# map each part's tile: the file does not set them. A composite scene's flight.dir names ${tile}
# or ${part} (a folder per part); its part block sets map_label and index_key only; tiles.first
# goes with tiles.of, an earlier composite scene. The flight's frame count is flight.frames (and
# frames_factor), never its config's flight.frames. A misplaced key is an error naming it.
#
# Text may name ${root} (the repository), ${data} (the shared data), ${work} (the cache folder),
# ${sim} (its simulated flights); in a scene also ${flight_frames} (its flight's frames), and in a
# composite scene ${tile} (a tile's name), ${part} (the tile's name after its last '_'),
# ${parts} (parts simulated), ${tiles} (tiles found) and ${skipped}: `skipped_note`, with
# ${skipped_tiles} the tiles left out, or nothing when none was.
#
# Frame counts are the suite's (glvl-bench --help): a flight's `frames` names one of frames,
# crossdate_tile_frames, crossdate_frames and sequential_frames, times `frames_factor` (1).

flights:
  # The turku test flights: a compass heading, as a flight controller without GNSS reports it
  # (the learned detectors turn frames north up with it; SIFT and ORB ignore it).
  turku:
    preset: realistic
    frames: frames
    config:
      seed: 1
      meta: {heading: true, heading_noise_deg: 5}
  # The hard preset tilts up to 15 deg: below 110 m the footprint still fits the 345 m tall test
  # region.
  turku-hard:
    preset: hard
    frames: frames
    config:
      seed: 2
      flight: {altitude_min_m: 70, altitude_max_m: 110}
      meta: {heading: true, heading_noise_deg: 5}
  # A cross-date flight: the realistic preset (mild photometric effects and change on top of the
  # real change between the dates), a random walk that steers around the map's holes, a compass
  # heading with 5 degrees of noise, at 12 m/s.
  crossdate:
    preset: realistic
    config:
      flight: {path: random_walk}
      meta: {heading: true, heading_noise_deg: 5}
  # A dense cross-date flight: 960 x 540 frames 0.5 s apart at 12 m/s (6 m), the altitude, turn
  # rate and tilt changing as smoothly as a drone's do at 2 frames a second. A gimbal holds the
  # camera within a degree of nadir: 5 degrees drawn afresh for every frame would move the frame
  # centre 11 m from one frame to the next at 125 m.
  sequential:
    like: crossdate
    frames: sequential_frames
    config:
      camera: {width: 960, height: 540}
      flight: {frame_interval_s: 0.5, altitude_step_m: 1, turn_sigma_deg: 4, max_tilt_deg: 1}

scenes:
  brighton:
    description: 18 real DJI frames (800 px), nadir, 40 m; orthophoto of the same flight (0.5 m/px)
    map: ${root}/data/brighton/map/odm_orthophoto.tif
    map_label: brighton orthophoto
    index_key: brighton
    frames: ${root}/data/brighton/frames
    truth: ${root}/data/brighton/truth.csv
    truth_alt: ${root}/data/brighton/truth_centre.csv
    camera: ${root}/data/brighton/camera.yaml
    # Not a map older than the flight: the orthophoto was made from these very photos, and
    # truth_centre.csv from the same reconstruction. Its frames' fixes are 2 map pixels off (the
    # relief the orthophoto's surface smooths, its 0.5 m pixels), not the default 4.
    map_accuracy_m: 1.0
    methods: [sift, orb, sift-exhaustive, orb-exhaustive, naive-sift, naive-sift-flann,
              dnn-glvl, dnn-glvl-separate, dnn-glvl-sift, dnn-xfeat, vlad-glvl, glvl-xfeat,
              xfeat-fine, xfeat-lightglue]

  turku-native:
    description: >-
      realistic simulated flight over the test tiles 00-05, 100-150 m, tilt <= 5 deg, heading
      along track; the whole tile map at native resolution
    map: ${data}/turku/tiles/map.csv
    map_label: turku tiles
    index_key: turku-tiles
    map_accuracy_m: 0  # frames rendered from the map searched
    flight:
      recipe: turku
      dir: turku
      source: ${data}/turku/tiles/map.csv
      # The test region; the learned-encoder work trains on the other tiles.
      area_tiles: [sat_map_00.png, sat_map_01.png, sat_map_02.png, sat_map_03.png,
                   sat_map_04.png, sat_map_05.png]
    methods: [sift, orb, sift-exhaustive, orb-exhaustive, naive-sift, naive-sift-flann,
              sift-no-altitude, dnn-glvl, dnn-xfeat, xfeat-lightglue]

  turku-1m:
    like: turku-native
    description: >-
      the same frames; the map degraded to 1 m/px (texture-sparse, like the paper's Village)
    map: ${work}/maps/turku-1m.tif
    map_from: {name: degrade, from: '${data}/turku/tiles/map.csv', resolution_m: 1}
    map_label: turku at 1 m/px
    index_key: turku-1m
    methods: [sift, orb, sift-exhaustive, orb-exhaustive, naive-sift, naive-sift-flann,
              dnn-glvl, dnn-glvl-separate, dnn-glvl-sift, dnn-xfeat, vlad-glvl, glvl-xfeat,
              xfeat-fine, xfeat-lightglue, xfeat-lightglue-no-heading, dnn-xfeat-no-heading]

  turku-hard:
    like: turku-native
    description: >-
      hard simulated flight over tiles 00-05, 70-110 m: strong photometric change, season
      shift, many changed regions, tilt <= 15 deg, random heading, JPEG 75; native map
    flight: {recipe: turku-hard, dir: turku-hard}
    methods: [sift, orb, sift-exhaustive, orb-exhaustive, naive-sift, naive-sift-flann,
              xfeat-lightglue]

  # xBD: each tile a map of its own (pre-fire), searched for frames rendered from its post-fire
  # image: a frame knows its area to about 460 m, as with a coarse position prior.
  xbd-santa-rosa:
    needs: [crossdate]
    optional: true
    cross_date: true
    description: >-
      cross-date: frames rendered from the post-fire (Oct 2017) satellite tiles of Santa
      Rosa, searched on the pre-fire ones (May/June 2017, partly another satellite and
      off-nadir angle), each tile its own 460 m map; ${flight_frames} frames per tile, 72 m apart,
      100-150 m, ${parts} of ${tiles} tiles${skipped}; pre/post co-registered to 1-4 m
    skipped_note: ' (no room for a footprint in the post image of ${skipped_tiles})'
    map_label: xBD pre-fire tiles
    tiles:
      dir: ${data}/crossdate/xbd_santa_rosa
      map_suffix: _pre.tif
      source_suffix: _post.tif
    part: {map_label: 'xBD ${part} pre-fire', index_key: 'xbd-${part}'}
    flight:
      recipe: crossdate
      dir: xbd/${tile}
      frames: crossdate_tile_frames
      config: {seed: 100, flight: {frame_interval_s: 6}}
    # Every preset, with and without a heading for the learned ones, and the naive baseline;
    # not the non-preset variants of the learned-plugin study.
    methods: &cross_date_methods
      [sift, orb, sift-exhaustive, orb-exhaustive, naive-sift, naive-sift-flann, dnn-glvl,
       dnn-glvl-separate, dnn-glvl-sift, dnn-xfeat, xfeat-lightglue, xfeat-lightglue-no-heading,
       dnn-xfeat-no-heading]

  joplin:
    needs: [crossdate]
    optional: true
    cross_date: true
    targeted: false
    description: >-
      cross-date stress case: frames rendered from the aerial image of Joplin after the May
      2011 tornado, searched on the one before (debris, stripped trees, tarps);
      ${flight_frames} frames, 48 m apart, 100-150 m; reported, not targeted
    map: ${data}/crossdate/joplin/joplin_pre.tif
    map_label: Joplin before the tornado
    index_key: joplin
    flight:
      recipe: crossdate
      dir: joplin
      source: ${data}/crossdate/joplin/joplin_post.tif
      frames: crossdate_frames
      config: {seed: 12, flight: {frame_interval_s: 4}}
    methods: *cross_date_methods

  # The sequential scenes (tracking, issue 14): tracked, and cold on the same flights for the
  # speed-up (not on the blackout copy).
  xbd-seq:
    needs: [crossdate]
    optional: true
    cross_date: true
    sequential: true
    description: >-
      cross-date sequential flights (tracking): frames rendered from the post-fire xBD tiles,
      searched on the pre-fire ones; ${parts} tiles, ${flight_frames} frames each, 960 x 540, 6 m
      apart (2 frames/s at 12 m/s), 100-150 m, a GNSS fix (sigma 4 m) for the first frame only
    map_label: xBD pre-fire tiles
    # The first tiles with room for a dense flight; the cold xBD scene's index.
    tiles: {of: xbd-santa-rosa, first: 4}
    part: {map_label: 'xBD ${part} pre-fire', index_key: 'xbd-${part}'}
    flight:
      recipe: sequential
      dir: xbd-seq/${part}
      # The camera's position from truth.csv moved 1.5 m east and 1.5 m south, sigma 4 m (GNSS,
      # and the frame centre up to 2.6 m from the point below a camera tilted 1 degree).
      gnss_first_frame: {sigma_m: 4, east_m: 1.5, south_m: 1.5}
      config: {seed: 200}
    methods: [xfeat-lightglue, xfeat-lightglue-track]

  xbd-seq-blackout:
    like: xbd-seq
    description: >-
      cross-date sequential flights (tracking): frames rendered from the post-fire xBD tiles,
      searched on the pre-fire ones; ${parts} tiles, ${flight_frames} frames each, 960 x 540, 6 m
      apart (2 frames/s at 12 m/s), 100-150 m, a GNSS fix (sigma 4 m) for the first frame only;
      frames 20-39 of each flight recorded black (a 20-frame blackout)
    # The same flights (same seed), frames [20, 40) of each recorded black.
    flight:
      dir: xbd-seq-blackout/${part}
      config: {flight: {blackout_start: 20, blackout_frames: 20}}
    methods: [xfeat-lightglue-track]

  joplin-seq:
    needs: [crossdate]
    optional: true
    cross_date: true
    sequential: true
    targeted: false
    description: >-
      cross-date stress case, sequential: the Joplin tornado pair, ${flight_frames} frames,
      960 x 540, 6 m apart, 10% of them dropped (gaps of 12 m and more), a GNSS fix for the
      first frame only; reported, not targeted
    map: ${data}/crossdate/joplin/joplin_pre.tif
    map_label: Joplin before the tornado
    index_key: joplin
    flight:
      recipe: sequential
      dir: joplin-seq
      source: ${data}/crossdate/joplin/joplin_post.tif
      frames_factor: 2
      gnss_first_frame: {sigma_m: 4, east_m: 1.5, south_m: 1.5}
      config: {seed: 212, flight: {drop_probability: 0.1}}
    methods: [xfeat-lightglue, xfeat-lightglue-track]

  # The scaling study: turku-1m's frames on mosaics of its map (scene_maps.cc): the original once,
  # with its own georeference, and mirrored, rolled, graded copies around it. Exhaustive search
  # over 1,000 km2 would take an hour a frame.
  scale-1x:
    like: turku-1m
    needs: [scaling]
    copies: 1
    description: the turku 1 m/px map
    map_label: turku 1 m/px, 1 x 1 copies
    methods: [sift, sift-exhaustive]
  scale-4x:
    like: scale-1x
    copies: 4
    description: >-
      2 x 2 mosaic of the 1 m/px map: the original and mirrored, rolled, graded copies
    map: ${work}/maps/turku-1m-x4.tif
    map_from: {name: mosaic, from: '${work}/maps/turku-1m.tif'}
    map_label: turku 1 m/px, 2 x 2 copies
    index_key: turku-1m-x4
  scale-16x:
    like: scale-4x
    copies: 16
    description: >-
      4 x 4 mosaic of the 1 m/px map: the original and mirrored, rolled, graded copies
    map: ${work}/maps/turku-1m-x16.tif
    map_label: turku 1 m/px, 4 x 4 copies
    index_key: turku-1m-x16
  scale-64x:
    like: scale-4x
    copies: 64
    description: >-
      8 x 8 mosaic of the 1 m/px map: the original and mirrored, rolled, graded copies
    map: ${work}/maps/turku-1m-x64.tif
    map_label: turku 1 m/px, 8 x 8 copies
    index_key: turku-1m-x64
  # The region-scale row (issue 15): about 1,000 km2.
  scale-1936x:
    like: scale-4x
    needs: [scaling, region]
    copies: 1936
    description: >-
      44 x 44 mosaic of the 1 m/px map: the original and mirrored, rolled, graded copies
    map: ${work}/maps/turku-1m-x1936.tif
    map_label: turku 1 m/px, 44 x 44 copies
    index_key: turku-1m-x1936
    methods: [sift]
