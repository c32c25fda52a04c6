"""C++ errors reach Python as the right exception types, with the library's messages.

std::invalid_argument (bad input, bad config) -> ValueError; std::runtime_error (I/O, GDAL) ->
RuntimeError; a Python value of the wrong type -> TypeError.
"""

import shutil

import numpy as np
import pytest

import glvl
from conftest import CAMERA_PATH, FRAMES, MAP_PATH


def test_bad_config_is_value_error(geo_map):
    with pytest.raises(ValueError, match="detector: unknown key 'max_feature'; known keys: "):
        glvl.Localizer(geo_map, {"detector": {"max_feature": 100}})
    with pytest.raises(ValueError, match="expected an integer"):
        glvl.Localizer(geo_map, {"detector": {"max_features": "many"}})
    with pytest.raises(ValueError, match="unknown detector 'surf'; registered: dnn, orb, sift"):
        glvl.Localizer(geo_map, {"detector": {"name": "surf"}})
    with pytest.raises(ValueError, match="unknown preset 'sfit'; presets: xfeat-lightglue, sift, orb"):
        glvl.Localizer(geo_map, "sfit")
    # A typo'd block merges over the preset, and the Localizer rejects it.
    assert glvl.resolve_config({"localiser": {}})["localiser"] == {}
    with pytest.raises(ValueError, match="unknown key 'localiser'"):
        glvl.Localizer(geo_map, {"localiser": {}})
    with pytest.raises(ValueError, match="give one of them"):
        glvl.Localizer(geo_map, {"preset": "orb"}, preset="sift")


def test_bad_plugin_options_are_value_errors():
    with pytest.raises(ValueError, match="unknown detector 'nope'"):
        glvl.Detector.create("nope")
    with pytest.raises(ValueError, match="missing key 'name'"):
        glvl.Detector.create({"max_features": 10})
    with pytest.raises(ValueError, match="max_features"):
        glvl.Detector.create({"name": "sift", "max_features": -1})
    with pytest.raises(ValueError, match="ratio"):
        glvl.Matcher.create({"name": "bruteforce", "ratio": 1.5})
    with pytest.raises(ValueError, match="unknown registry"):
        glvl.registry.description("plugin", "sift")
    with pytest.raises(ValueError, match="unknown detector 'x'"):
        glvl.registry.description("detector", "x")


def test_bad_images_are_value_errors(localizer):
    sift = glvl.Detector.create("sift")
    with pytest.raises(ValueError, match="dtype uint8, got float32"):
        localizer.localize(np.zeros((100, 100), dtype=np.float32))
    with pytest.raises(ValueError, match=r"HxW \(gray\) or HxWx3 \(BGR\), got shape \(10, 10, 4\)"):
        localizer.localize(np.zeros((10, 10, 4), dtype=np.uint8))
    with pytest.raises(ValueError, match="got shape"):
        sift.detect(np.zeros(10, dtype=np.uint8))
    with pytest.raises(ValueError, match="empty"):
        sift.detect(np.zeros((0, 10), dtype=np.uint8))
    with pytest.raises(ValueError, match="mask"):
        sift.detect(np.zeros((10, 10), dtype=np.uint8), mask=np.zeros((5, 5), dtype=np.uint8))
    with pytest.raises(TypeError, match="numpy array"):
        sift.detect("image.jpg")
    sift_d = sift.detect(np.full((64, 64), 128, dtype=np.uint8))[1]
    orb_d = glvl.Detector.create("orb").detect(np.full((64, 64), 128, dtype=np.uint8))[1]
    with pytest.raises(ValueError, match="norm"):
        glvl.Matcher.create("bruteforce").match(
            np.ones((3, 128), np.float32), np.ones((3, 32), np.uint8)
        )
    assert len(sift_d) == len(orb_d) == 0  # a blank image has no features: not an error


def test_an_unmatched_frame_is_a_fix_not_an_exception(localizer):
    fix = localizer.localize(np.full((200, 300), 90, dtype=np.uint8))
    assert not fix.success and "blank frame" in fix.reason
    assert repr(fix).startswith("Fix(success=False, reason='blank frame")


def test_bad_camera_and_meta_are_value_errors(localizer, frame_image):
    with pytest.raises(ValueError, match="missing required key 'height'"):
        glvl.Camera({"width": 3})
    with pytest.raises(ValueError, match="unknown key 'focal'"):
        glvl.Camera({"width": 3, "height": 2, "fx": 1, "fy": 1, "cx": 1, "cy": 1, "focal": 2})
    with pytest.raises(ValueError, match="FrameMeta: unknown key 'altitude'; known keys: rel_alt"):
        localizer.localize(frame_image, {"altitude": 40})
    with pytest.raises(ValueError, match="expected a number or None"):
        glvl.FrameMeta({"yaw_deg": "north"})
    with pytest.raises(ValueError, match="aspect ratio"):
        glvl.Camera.load(CAMERA_PATH).resized(100, 100)


def test_io_failures_are_runtime_errors(tmp_path):
    with pytest.raises(RuntimeError, match="no such file"):
        glvl.GeoMap(tmp_path / "missing.tif")
    garbage = tmp_path / "garbage.tif"
    garbage.write_bytes(b"not a tiff")
    with pytest.raises(RuntimeError, match="garbage.tif"):
        glvl.GeoMap(garbage)
    with pytest.raises(RuntimeError, match="missing.jpg"):
        glvl.read_image(tmp_path / "missing.jpg")
    with pytest.raises(RuntimeError, match="missing.jpg"):
        glvl.read_image_meta(tmp_path / "missing.jpg")
    with pytest.raises(RuntimeError, match="missing.yaml"):
        glvl.load_config(tmp_path / "missing.yaml")
    with pytest.raises(RuntimeError, match="missing.yaml"):
        glvl.Camera.load(tmp_path / "missing.yaml")
    with pytest.raises(RuntimeError, match="missing.csv"):
        glvl.read_truth_csv(tmp_path / "missing.csv")
    with pytest.raises(RuntimeError, match="not a folder"):
        glvl.Localizer(glvl.GeoMap(MAP_PATH), "orb").localize_many(tmp_path / "no-frames")


def test_bad_files_are_value_errors(tmp_path):
    # A JPEG without geotransform is not a map.
    with pytest.raises(ValueError, match="geo-referenced|geotransform"):
        glvl.GeoMap(FRAMES / "DJI_0018.JPG")
    broken = tmp_path / "broken.yaml"
    broken.write_text("detector: {name: sift\n")
    with pytest.raises(ValueError, match="broken.yaml"):
        glvl.load_config(broken)
    truth = tmp_path / "truth.csv"
    truth.write_text("frame,lat,lon\na.jpg,north,3\n")
    with pytest.raises(ValueError, match="truth.csv"):
        glvl.read_truth_csv(truth)
    frames = tmp_path / "frames"
    frames.mkdir()
    (frames / "notes.txt").write_text("no images here")
    with pytest.raises(ValueError, match="no .jpg, .png or .tif images"):
        glvl.Localizer(glvl.GeoMap(MAP_PATH), "orb").localize_many(frames)


def test_wrong_python_types_are_type_errors(geo_map):
    with pytest.raises(TypeError):
        glvl.Localizer(geo_map, 42)
    with pytest.raises(TypeError, match="not a number, string"):
        glvl.Localizer(geo_map, {"detector": {"name": object()}})
    with pytest.raises(TypeError):
        glvl.GeoMap(None)
