"""The check every export script ends with: OpenCV DNN (what the C++ plugins run) reproduces
PyTorch's outputs on the exported graph."""

import sys

import numpy as np


def check_opencv(onnx_path, inputs, references, tolerance):
    """Runs `onnx_path` through cv2.dnn on `inputs` ([(name, array)]) and exits naming the first
    output of `references` ([(name, array)]) it misses by more than `tolerance`."""
    import cv2

    dnn = cv2.dnn.readNetFromONNX(onnx_path)
    for name, value in inputs:
        dnn.setInput(np.asarray(value, dtype=np.float32), name)
    got = dnn.forward([name for name, _ in references])
    for (name, reference), out in zip(references, got):
        diff = float(np.abs(np.asarray(reference) - out).max())
        print(f"OpenCV DNN vs PyTorch: {name} {tuple(out.shape)} max |diff| = {diff:.2e}")
        if diff > tolerance:
            sys.exit(f"OpenCV DNN runs {onnx_path} to a different {name} (tolerance "
                     f"{tolerance})")
