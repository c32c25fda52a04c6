# The benchmark's methods (glvl-bench, Methods()): each a glvl preset, or the naive OpenCV
# baseline, and how the frames are given to it. Keys, all optional (bench/bench.h, Method):
#   preset      the glvl preset (none: the naive baseline)
#   overrides   config blocks merged over the preset (a retriever from another preset, ...)
#   learned     uses plugins/dnn            naive      the naive baseline; flann: its FLANN variant
#   altitude    the frames' altitude given (default true); heading: their compass heading (true)
#   retrieval   has a retrieval stage whose recall is measured (true); exhaustive: matches all
#   tracking    the frames are tracked as a flight
# Each scene of bench/scenes.yaml names the methods it runs.
sift: {preset: sift}
orb: {preset: orb}
sift-exhaustive: {preset: sift-exhaustive, retrieval: false, exhaustive: true}
orb-exhaustive: {preset: orb-exhaustive, retrieval: false, exhaustive: true}
naive-sift: {naive: true, retrieval: false}
naive-sift-flann: {naive: true, flann: true, retrieval: false}
sift-no-altitude: {preset: sift, altitude: false}
# The learned plugins (plugins/dnn), as the paper's table: joint and non-joint GLVL encoder, GLVL
# retrieval + SIFT, classical retrieval + GLVL matching, XFeat with either retrieval.
dnn-glvl: {preset: dnn-glvl, learned: true}
dnn-glvl-separate: {preset: dnn-glvl-separate, learned: true}
dnn-glvl-sift: {preset: dnn-glvl-sift, learned: true}
dnn-xfeat: {preset: dnn-xfeat, learned: true}
vlad-glvl:
  preset: dnn-glvl
  learned: true
  overrides: {retriever: {name: vlad, words: 64}}
glvl-xfeat:
  preset: dnn-xfeat
  learned: true
  overrides: {retriever: {name: dnn, model: glvl_joint}}
# XFeat on a finer index (a coarse map enlarged 3x rather than 2x) with the frame smoothed to
# match (localizer.frame_blur_px): more accurate, slower; not a preset.
xfeat-fine:
  preset: dnn-xfeat
  learned: true
  overrides: {index: {upsample: 3}, localizer: {frame_blur_px: 1}}
# XFeat + LightGlue behind the screen (issue 12), and the learned methods without the compass
# heading: the rotation search.
xfeat-lightglue: {preset: xfeat-lightglue, learned: true}
xfeat-lightglue-no-heading: {preset: xfeat-lightglue, learned: true, heading: false}
dnn-xfeat-no-heading: {preset: dnn-xfeat, learned: true, heading: false}
# Tracking (issue 14): the default preset on the sequential flights, tracked.
xfeat-lightglue-track: {preset: xfeat-lightglue, learned: true, tracking: true}
