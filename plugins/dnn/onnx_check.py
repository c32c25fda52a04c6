"""What every export script shares: its start (the command line, a seeded PyTorch on at most two
threads) and the check it ends with, that OpenCV DNN (what the C++ plugins run) reproduces
PyTorch's outputs on the exported graph."""

import argparse
import os
import sys

import numpy as np


def start_export(description):
    """Parses the export command line (--skip-opencv-check) and returns (args, cv2, torch), torch
    seeded with 0 and on at most two threads, so that an export writes the same bytes again."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--skip-opencv-check", action="store_true",
                        help="do not run the ONNX file through cv2.dnn")
    args = parser.parse_args()

    import cv2
    import torch

    torch.manual_seed(0)
    torch.set_num_threads(max(1, min(2, os.cpu_count() or 1)))
    return args, cv2, torch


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
