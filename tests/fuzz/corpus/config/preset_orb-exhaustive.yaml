detector: {name: orb, max_features: 2000, fast_threshold: 10}
matcher: {name: bruteforce, ratio: 0.9, mutual: true}
retriever: {name: exhaustive}
ransac: {min_inliers: 12}
localizer: {top_k: 0}
