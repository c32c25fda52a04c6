# The benchmark's targets (bench/targets.cc, Targets()): the thresholds the report checks its rows
# against, and the scenes and methods each group is measured on. Every key is required and an
# unknown one is an error; a method must be one of bench/methods.yaml. How each group measures
# (pooled frames, the worst scene, ratios) is code, one function per group.
# The targeted cross-date scenes (scenes.yaml), pooled; the default preset with and without heading.
cross_date:
  within_5m_pct: 70              # of all their frames
  worst_scene_within_5m_pct: 40  # in each scene
  wrong_m: 10                    # no reported fix wrong by more than this
  median_time_s: 0.5             # per frame
same_source:
  # Every frame within 5 m with the default preset.
  default_scenes: [turku-native, turku-1m, turku-hard]
  default_within_5m_pct: 100
  native_scene: turku-native  # the paper-size map: the best and the default preset
  native_median_m: 0.5
  native_within_5m_pct: 99
  village_scene: turku-1m     # the paper's texture-sparse Village
  village_within_5m_pct: 90
  village_ale_m: 2.39         # the paper's average localization error there
baseline:  # the naive OpenCV baseline, on same_source's scenes
  naive_methods: [naive-sift, naive-sift-flann]
  naive_within_5m_pct: 50     # village_scene: the naive baseline keeps fewer frames within 5 m
  native_median_time_s: 0.2   # native_scene, no position prior
  speedup: 5                  # native_scene: this much faster than the naive baseline, as accurate
best_preset:  # the best preset: the most frames within 5 m on this scene, then the fastest
  scene: turku-native
  candidates: [sift, orb, sift-exhaustive, orb-exhaustive]
scaling:
  method: sift                # its time per frame from one scene to the other grows less than
  time_growth: 2
  exhaustive_method: sift-exhaustive  # reported beside it
  from_scene: scale-1x
  to_scene: scale-16x
learned:  # the learned plugins (issue 6)
  scene: turku-1m
  retrieval_method: dnn-glvl           # its recall@1 above the classical retriever's
  separate_method: dnn-glvl-separate   # reported beside it
  classical_method: sift               # the best learned method at least as accurate, faster
