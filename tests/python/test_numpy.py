"""numpy <-> C++ conversions: images in without copies, arrays out owning their data."""

import numpy as np
import pytest

import glvl
from glvl import _core
from conftest import FRAMES


def address(array: np.ndarray) -> int:
    return array.__array_interface__["data"][0]


@pytest.mark.parametrize("shape", [(7, 5), (7, 5, 1), (7, 5, 3)])
def test_image_round_trip(shape):
    image = np.random.default_rng(1).integers(0, 256, size=shape, dtype=np.uint8)
    back = _core._image_roundtrip(image)
    assert back.dtype == np.uint8
    # HxWx1 comes back as HxW (one channel is gray).
    np.testing.assert_array_equal(back, image.reshape(shape[:2]) if shape[-1] == 1 else image)
    assert _core._image_view(image)[1:] == (7, 5, 3 if shape[-1] == 3 else 1)


def test_contiguous_uint8_images_are_not_copied():
    image = np.zeros((40, 30, 3), dtype=np.uint8)
    assert _core._image_view(image)[0] == address(image)
    gray = np.zeros((40, 30), dtype=np.uint8)
    assert _core._image_view(gray)[0] == address(gray)
    # Read-only arrays are accepted as they are too.
    gray.flags.writeable = False
    assert _core._image_view(gray)[0] == address(gray)


def test_views_are_copied_once_into_a_contiguous_image():
    bgr = np.random.default_rng(2).integers(0, 256, size=(6, 4, 3), dtype=np.uint8)
    rgb = bgr[..., ::-1]  # the documented way to pass an RGB image: a view, so numpy copies it
    assert _core._image_view(rgb)[0] != address(bgr)
    np.testing.assert_array_equal(_core._image_roundtrip(rgb), rgb)
    crop = bgr[1:5, 1:3]
    np.testing.assert_array_equal(_core._image_roundtrip(crop), crop)


def test_bool_images_become_zero_and_one():
    mask = np.array([[True, False], [False, True]])
    np.testing.assert_array_equal(_core._image_roundtrip(mask), mask.astype(np.uint8))


def test_arrays_from_cpp_own_their_data_through_a_capsule():
    image = glvl.read_image(FRAMES / "DJI_0024.JPG")  # HxWx3 BGR, straight from cv::imread
    assert image.shape == (450, 800, 3) and image.dtype == np.uint8
    assert not image.flags.owndata and type(image.base).__name__ == "PyCapsule"
    gray = glvl.read_image(FRAMES / "DJI_0024.JPG", gray=True)
    assert gray.shape == (450, 800)
    del image  # the capsule frees the cv::Mat; gray is independent
    assert gray.sum() > 0


def test_detector_output_arrays(frame_image):
    keypoints, descriptors = glvl.Detector.create({"name": "sift", "max_features": 300}).detect(
        frame_image
    )
    assert keypoints.shape == (300, 2) and keypoints.dtype == np.float32
    assert descriptors.shape == (300, 128) and descriptors.dtype == np.float32
    h, w = frame_image.shape[:2]
    assert (keypoints >= -0.5).all() and (keypoints[:, 0] < w - 0.5).all()
    assert (keypoints[:, 1] < h - 0.5).all()


def test_fix_and_camera_matrices_are_numpy():
    fix = glvl.Fix()
    np.testing.assert_array_equal(fix.map_from_frame, np.eye(3))
    h = np.arange(9, dtype=np.float64).reshape(3, 3)
    fix.map_from_frame = h
    np.testing.assert_array_equal(fix.map_from_frame, h)
    assert fix.to_dict()["map_from_frame"] == [(0.0, 1.0, 2.0), (3.0, 4.0, 5.0), (6.0, 7.0, 8.0)]
    camera = glvl.Camera(width=100, height=50, fx=80, fy=81, cx=49.5, cy=24.5)
    np.testing.assert_array_equal(camera.K, [[80, 0, 49.5], [0, 81, 24.5], [0, 0, 1]])
