detector: {name: orb, max_features: 2000, fast_threshold: 10}
matcher: {name: bruteforce, ratio: 0.9, mutual: true}
retriever: {name: vlad, words: 64}
ransac: {min_inliers: 12}
