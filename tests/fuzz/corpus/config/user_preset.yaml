# A user's file over a preset
preset: sift
detector: {max_features: 3000}
ransac: {min_inliers: 12, method: magsac}
tracking: {map_interval: 3, odometry: {detector: {max_features: 800}}}
