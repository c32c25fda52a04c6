detector: {name: sift, max_features: 2500, contrast_threshold: 0.01}
matcher: {name: bruteforce, ratio: 0.9, mutual: false}
retriever: {name: vlad, words: 64}
ransac: {min_inliers: 10}
