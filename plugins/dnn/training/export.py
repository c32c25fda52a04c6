"""Export of a trained GLVL encoder: the ONNX graph, its sidecar, the C++ reference outputs, and
the check that OpenCV DNN reproduces PyTorch on them (the C++ tests then check the plugin against
the reference files)."""

import os
import time

import cv2
import numpy as np
import torch

from contract import (DETECTION_THRESHOLD, MAX_FEATURES, NMS_RADIUS, TOLERANCE, INPUT_SCALE,
                      sidecar_fields, write_sidecar)
from data import ROOT
from model import export_onnx
from postprocess import gem, postprocess

# The reference input: a brighton crop of the export size.
TEST_IMAGE = os.path.join(ROOT, "tests", "dnn", "data", "brighton_256x320.png")
EXPORT_HEIGHT, EXPORT_WIDTH = 256, 320

SIDECAR_COMMENT = """GLVL encoder ({kind}),
made by plugins/dnn/training/train.py; see MODEL_CARD.md.
Post-processing (C++): softmax over the 65 semi channels, drop the dustbin, depth-to-space,
9x9 max-filter NMS, threshold, top-k; the desc map L2-normalised per cell, descriptor (i, j) at
the pixel (8j + 3.5, 8i + 3.5), sampled bilinearly and L2-normalised again.
GeM: (mean(max(x, 1e-6)^p))^(1/p), then L2."""


def reference_input(path=TEST_IMAGE):
    gray = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
    assert gray is not None and gray.shape == (EXPORT_HEIGHT, EXPORT_WIDTH), path
    return gray.astype(np.float32)[None, None] * np.float32(INPUT_SCALE)


def write_reference(path, outputs, kps, descs, g, p):
    """The C++ tests' reference file: raw outputs, keypoints, descriptors, global descriptor."""
    fs = cv2.FileStorage(path, cv2.FILE_STORAGE_WRITE)
    for key, val in zip(("semi", "desc", "global"), outputs):
        fs.write(key, np.ascontiguousarray(val.reshape(val.shape[0], -1), np.float32))
    fs.write("keypoints", kps)
    fs.write("descriptors", descs)
    fs.write("global_descriptor", g[None])
    fs.write("tolerance", TOLERANCE)
    fs.write("max_features", MAX_FEATURES)
    fs.write("nms_radius", NMS_RADIUS)
    fs.write("detection_threshold", DETECTION_THRESHOLD)
    fs.write("gem_p", p)
    fs.write("desc_sample", "desc L2-normalised per cell, bilinear at ((x + 0.5) / 8 - 0.5, "
             "(y + 0.5) / 8 - 0.5) with zero padding, L2-normalised")
    fs.release()


def check_dnn(onnx_path, x, outputs, kps):
    """cv2.dnn on the ONNX against PyTorch's raw outputs and keypoints: the largest differences,
    its keypoint count, whether they are PyTorch's, and its 608 x 608 time (ms)."""
    dnn = cv2.dnn.readNetFromONNX(onnx_path)
    dnn.setInput(x)
    outs = dnn.forward(["semi", "desc", "global"])
    diffs = {k: float(np.abs(o[0] - r).max())
             for k, o, r in zip(("semi", "desc", "global"), outs, outputs)}
    k2, _ = postprocess(outs[0][0], outs[1][0])
    same = len(k2) == len(kps) and np.array_equal(k2[:, :2], kps[:, :2])
    big = np.zeros((1, 1, 608, 608), np.float32)
    times = []
    for _ in range(6):  # the first is a warm-up
        t0 = time.time()
        dnn.setInput(big)
        dnn.forward(["semi", "desc", "global"])
        times.append(time.time() - t0)
    return diffs, len(k2), same, float(np.median(times[1:]) * 1000)


def export(net, name, models_dir, refs_dir, log=print):
    """Writes <models_dir>/<name>.onnx and .yaml and <refs_dir>/<name>_reference.yml.gz; raises
    when cv2.dnn differs from PyTorch by TOLERANCE / 5 or more."""
    os.makedirs(models_dir, exist_ok=True)
    os.makedirs(refs_dir, exist_ok=True)
    onnx_path = os.path.join(models_dir, f"{name}.onnx")
    export_onnx(net, onnx_path, EXPORT_HEIGHT, EXPORT_WIDTH)
    p = float(net.gem.p.clamp(min=1.0).item())
    kind = "non-joint baseline: two encoders" if net.separate else "jointly trained"
    write_sidecar(os.path.join(models_dir, f"{name}.yaml"),
                  sidecar_fields(name, p, net.descriptor_dim, net.global_dim),
                  SIDECAR_COMMENT.format(kind=kind))
    x = reference_input()
    with torch.no_grad():
        outputs = [t[0].numpy() for t in net(torch.from_numpy(x))]
    kps, descs = postprocess(outputs[0], outputs[1])
    write_reference(os.path.join(refs_dir, f"{name}_reference.yml.gz"), outputs, kps, descs,
                    gem(outputs[2], p), p)
    diffs, dnn_keypoints, same, ms_608 = check_dnn(onnx_path, x, outputs, kps)
    log(f"{name}: exported {onnx_path} ({os.path.getsize(onnx_path) / 1e6:.2f} MB), gem_p {p:.3f}, "
        f"{len(kps)} reference keypoints; cv2.dnn vs PyTorch max abs diff {diffs}; "
        f"cv2.dnn keypoints {dnn_keypoints} (same: {same}); "
        f"cv2.dnn 608x608 forward {ms_608:.0f} ms median")
    assert max(diffs.values()) < TOLERANCE / 5, diffs
    return dict(diffs=diffs, ms_608=ms_608, keypoints=len(kps), gem_p=p)
