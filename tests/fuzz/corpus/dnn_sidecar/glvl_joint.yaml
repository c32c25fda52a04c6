# GLVL encoder (jointly trained),
# made by plugins/dnn/training/train.py; see MODEL_CARD.md.
# Post-processing (C++): softmax over the 65 semi channels, drop the dustbin, depth-to-space,
# 9x9 max-filter NMS, threshold, top-k; the desc map L2-normalised per cell, descriptor (i, j) at
# the pixel (8j + 3.5, 8i + 3.5), sampled bilinearly and L2-normalised again.
# GeM: (mean(max(x, 1e-6)^p))^(1/p), then L2.
model: glvl_joint
onnx: glvl_joint.onnx
input_scale: 0.00392156862745098
input_multiple: 16
cell: 8
semi: semi
desc: desc
heatmap: ""
global: global
gem_p: 2.978401
descriptor_dim: 64
global_dim: 256
detection_threshold: 0.002
nms_radius: 4
descriptor_sampling: bilinear
normalize_dense: true
