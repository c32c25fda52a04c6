detector: {name: dnn, model: xfeat, max_features: 2000, detection_threshold: -1.0, nms_radius: -1}
matcher: {name: lightglue, max_keypoints: 512, model: xfeat_lighterglue, min_confidence: -1.0}
retriever: {name: vlad, words: 64, training_samples: 60000, iterations: 15, power: 0.5}
index: {upsample: 1, fine_upsample: 2, tiling: {size: 150.0, stride: 75.0, unit: m}, min_resolution_m: 0.25, fine_frame_px: 240, seed: 0}
localizer: {top_k: 10, early_exit_inliers: 40, scale_search_min_mpp: 0.01, scale_search_max_mpp: 2.0, scale_search_step: 2.0, scale_tolerance: 1.5, rotation_step_deg: 45.0, heading_tolerance_deg: 0.0, turn_tolerance_deg: 30.0, max_anisotropy: 1.2, uncertainty_scale: 1.2, uncertainty_floor_px: 0.26, max_frame_size: 1600, frame_blur_px: 0.0}
screen: {keep: 1, max_features: 1000, refine_turn_deg: 10.0, matcher: {name: bruteforce, ratio: 1.0, mutual: true, max_matches: 0}}
ransac: {min_inliers: 10, method: magsac, threshold_px: 3.0, confidence: 0.9999, max_iterations: 10000, seed: 0}
preset: xfeat-lightglue
map:
  accuracy_m: 1.0
refinement:
  loss: cauchy
  loss_scale_px: 2.0
  max_iterations: 50
integrity:
  min_confidence: 0.9
  risk: 0.001
  model: [-2.686, 0.8124, -0.0914, 2.9872, 13.1774, -8.349, 0.0, -0.5927]
