detector: {name: dnn, model: glvl_separate, max_features: 2000}
matcher: {name: bruteforce, ratio: 0.9, mutual: true}
retriever: {name: dnn, model: glvl_separate}
ransac: {min_inliers: 10}
localizer: {uncertainty_scale: 4.5}
