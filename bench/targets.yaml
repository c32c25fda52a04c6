# The benchmark's targets: the thresholds the report checks its rows against (bench/targets.cc,
# Targets()). Every key is required and an unknown one is an error; which scenes and methods each
# group is measured on is code (the groups' comments say which).
cross_date:  # the targeted cross-date scenes, pooled; the default preset with and without heading
  within_5m_pct: 70              # of all their frames
  worst_scene_within_5m_pct: 40  # in each scene
  wrong_m: 10                    # no reported fix wrong by more than this
  median_time_s: 0.5             # per frame
same_source:
  default_within_5m_pct: 100  # turku-native, turku-1m and turku-hard with the default preset
  native_median_m: 0.5        # turku-native, the best and the default preset
  native_within_5m_pct: 99
  village_within_5m_pct: 90   # turku-1m, the paper's texture-sparse Village
  village_ale_m: 2.39         # the paper's average localization error there
baseline:
  naive_within_5m_pct: 50     # turku-1m: the naive OpenCV baseline keeps fewer frames within 5 m
  native_median_time_s: 0.2   # turku-native, no position prior, paper-size map
  speedup: 5                  # turku-native: this much faster than the naive baseline, as accurate
scaling:
  time_growth: 2              # sift: time per frame from scale-1x to scale-16x grows less than this
