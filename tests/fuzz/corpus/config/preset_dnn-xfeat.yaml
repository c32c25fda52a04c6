detector: {name: dnn, model: xfeat, max_features: 2000}
matcher: {name: bruteforce, ratio: 0.9, mutual: true}
retriever: {name: vlad, words: 64}
ransac: {min_inliers: 10}
