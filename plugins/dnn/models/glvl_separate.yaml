# GLVL encoder (non-joint baseline: two encoders),
# made by plugins/dnn/training/train.py; see MODEL_CARD.md.
# Post-processing (C++): softmax over the 65 semi channels, drop the dustbin, depth-to-space,
# 9x9 max-filter NMS, threshold, top-k; descriptor (i, j) belongs to the pixel (8j + 3.5, 8i + 3.5),
# sampled bilinearly and L2-normalised. GeM: (mean(max(x, 1e-6)^p))^(1/p), then L2.
model: glvl_separate
onnx: glvl_separate.onnx
input_scale: 0.00392156862745098
input_multiple: 16
cell: 8
semi: semi
desc: desc
heatmap: ""
global: global
gem_p: 3.001000
descriptor_dim: 64
global_dim: 256
