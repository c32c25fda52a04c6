"""Detectors, matchers and the plugin registry from Python."""

import numpy as np
import pytest

import glvl
from conftest import FRAMES


def test_registry_lists_the_builtin_plugins():
    assert glvl.registry.detectors() == ["dnn", "orb", "sift"]
    assert glvl.registry.matchers() == ["bruteforce", "flann", "lightglue"]
    assert glvl.registry.retrievers() == ["dnn", "exhaustive", "vlad"]
    assert "RootSIFT" in glvl.registry.description("detector", "sift")
    described = glvl.registry.describe()
    assert set(described) == {"detector", "matcher", "retriever"}
    assert set(described["matcher"]) == {"bruteforce", "flann", "lightglue"}
    glvl.register_builtin_plugins()  # idempotent
    assert glvl.registry.detectors() == ["dnn", "orb", "sift"]


def test_detector_by_name_or_dict(frame_image):
    sift = glvl.Detector.create("sift")
    assert (sift.name, sift.norm) == ("sift", "L2")
    assert sift.config["max_features"] == 4000  # the resolved block, defaults filled in
    orb = glvl.Detector.create({"name": "orb", "max_features": 500})
    keypoints, descriptors = orb.detect(frame_image)
    assert orb.norm == "Hamming" and descriptors.dtype == np.uint8
    assert len(keypoints) == len(descriptors) <= 500
    # BGR and its gray version give the same features (BGR is converted to gray).
    gray = glvl.read_image(FRAMES / "DJI_0024.JPG", gray=True)
    k_gray, d_gray = orb.detect(gray)
    assert len(k_gray) == len(keypoints)


def test_detector_mask_and_determinism(frame_image):
    sift = glvl.Detector.create({"name": "sift", "max_features": 200})
    keypoints, descriptors = sift.detect(frame_image)
    again, again_descriptors = sift.detect(frame_image.copy())
    np.testing.assert_array_equal(keypoints, again)
    np.testing.assert_array_equal(descriptors, again_descriptors)
    mask = np.zeros(frame_image.shape[:2], dtype=bool)
    mask[:, :400] = True
    masked, _ = sift.detect(frame_image, mask=mask)
    assert len(masked) > 0 and (masked[:, 0] < 400.5).all()


def test_matcher_returns_index_pairs_and_distances(frame_image):
    _, descriptors = glvl.Detector.create({"name": "sift", "max_features": 300}).detect(frame_image)
    order = np.random.default_rng(3).permutation(len(descriptors))
    matcher = glvl.Matcher.create({"name": "bruteforce", "ratio": 0.8})
    indices, distances = matcher.match(descriptors, descriptors[order])
    assert indices.dtype == np.int32 and indices.shape[1] == 2 and distances.dtype == np.float32
    assert len(indices) > 250
    # Each query row finds its own copy in the shuffled train set, at distance 0.
    np.testing.assert_array_equal(order[indices[:, 1]], indices[:, 0])
    assert (distances == 0).all()
    flann_indices, _ = glvl.Matcher.create("flann").match(descriptors, descriptors[order])
    assert len(flann_indices) > 250
    empty_indices, empty_distances = matcher.match(descriptors[:0], descriptors)
    assert empty_indices.shape == (0, 2) and empty_distances.shape == (0,)
