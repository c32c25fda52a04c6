"""The reference post-processing of the GLVL encoder's outputs, the Python twin of the C++ dnn
plugin's (`plugins/dnn/`): what the reference files the C++ tests compare against are made with.
numpy and OpenCV only."""

import cv2
import numpy as np

from contract import CELL, DETECTION_THRESHOLD, GEM_EPS, MAX_FEATURES, NMS_RADIUS


def postprocess(semi, desc, max_features=MAX_FEATURES, nms_radius=NMS_RADIUS,
                threshold=DETECTION_THRESHOLD):
    """semi 65 x h x w, desc D x h x w -> keypoints N x 3 (x, y, score), descriptors N x D."""
    _, h, w = semi.shape
    e = np.exp(semi - semi.max(axis=0, keepdims=True))
    prob = e / e.sum(axis=0, keepdims=True)
    heat = prob[:CELL * CELL].reshape(CELL, CELL, h, w).transpose(2, 0, 3, 1)
    heat = heat.reshape(h * CELL, w * CELL)
    k = 2 * nms_radius + 1
    peak = cv2.dilate(heat, np.ones((k, k), np.uint8))
    ys, xs = np.nonzero((heat >= peak) & (heat > threshold))
    score = heat[ys, xs]
    order = np.argsort(-score, kind="stable")[:max_features]
    xs, ys, score = xs[order], ys[order], score[order]
    kps = np.stack([xs, ys, score], 1).astype(np.float32)
    return kps, sample_descriptors(desc, xs, ys)


def sample_descriptors(desc, xs, ys):
    """Dense L2 normalisation (normalize_dense: true), then bilinear sampling with zero padding:
    descriptor (i, j) sits at the cell centre (CELL j + 3.5, CELL i + 3.5), grid_sample's
    align_corners = false convention, as the C++ SampleMap(); each L2-normalised again."""
    desc = desc / np.maximum(np.linalg.norm(desc, axis=0, keepdims=True), 1e-12)
    padded = np.pad(desc, ((0, 0), (1, 1), (1, 1)))
    u = (np.asarray(xs) + 0.5) / CELL - 0.5
    v = (np.asarray(ys) + 0.5) / CELL - 0.5
    x0, y0 = np.floor(u).astype(int), np.floor(v).astype(int)
    ax, ay = (u - x0)[None], (v - y0)[None]
    x0, y0 = x0 + 1, y0 + 1  # into the padded map
    s = (padded[:, y0, x0] * (1 - ax) * (1 - ay) + padded[:, y0, x0 + 1] * ax * (1 - ay)
         + padded[:, y0 + 1, x0] * (1 - ax) * ay + padded[:, y0 + 1, x0 + 1] * ax * ay).T
    s = s / np.maximum(np.linalg.norm(s, axis=1, keepdims=True), 1e-12)
    return s.astype(np.float32)


def gem(global_map, p):
    """GeM pooling of a C x h x w map, (mean(max(x, GEM_EPS)^p))^(1/p), then L2."""
    g = (np.maximum(global_map, GEM_EPS) ** p).mean(axis=(1, 2)) ** (1.0 / p)
    return (g / max(np.linalg.norm(g), 1e-12)).astype(np.float32)
