detector: {name: dnn, model: xfeat, max_features: 2000}
matcher: {name: lightglue, max_keypoints: 512}
retriever: {name: vlad, words: 64}
index: {upsample: 1, fine_upsample: 2}
localizer: {top_k: 10, early_exit_inliers: 40}
screen: {keep: 1, max_features: 1000}
ransac: {min_inliers: 10}
