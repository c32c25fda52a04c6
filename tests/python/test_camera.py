"""camera from Python: Camera and FrameMeta as classes that also accept dicts."""

import pytest

import glvl
from conftest import CAMERA_PATH, FRAMES


def test_camera_load_dict_and_round_trip():
    camera = glvl.Camera.load(CAMERA_PATH)
    assert (camera.width, camera.height, camera.fx, camera.cx) == (4000, 2250, 2246.762, 1999.5)
    assert camera.k1 == 0.006 and camera.has_distortion and camera.is_valid()
    assert glvl.Camera(camera.to_dict()) == camera
    assert glvl.Camera.from_dict(camera.to_dict()) == camera
    assert glvl.Camera(**camera.to_dict()) == camera
    small = camera.resized(800, 450)
    assert (small.width, small.fx) == (800, pytest.approx(2246.762 / 5))
    assert glvl.Camera.from_focal_35mm(4000, 3000, 24).cx == 1999.5
    assert not glvl.Camera().is_valid()


def test_frame_meta_fields_dicts_and_update():
    meta = glvl.FrameMeta(rel_alt_m=40, yaw_deg=45.5)
    assert (meta.rel_alt_m, meta.yaw_deg, meta.pitch_deg) == (40.0, 45.5, None)
    assert meta == glvl.FrameMeta({"rel_alt_m": 40, "yaw_deg": 45.5, "roll_deg": None})
    meta.update({"yaw_deg": 10, "pitch_deg": -90})  # a dict is accepted for a FrameMeta
    assert meta.to_dict() == {
        "rel_alt_m": 40.0,
        "yaw_deg": 10.0,
        "pitch_deg": -90.0,
        "roll_deg": None,
        "focal_35mm": None,
        "prior_lat": None,
        "prior_lon": None,
        "prior_radius_m": None,
    }
    assert repr(meta) == "FrameMeta(rel_alt_m=40.0, yaw_deg=10.0, pitch_deg=-90.0)"
    # A position prior travels in the same object (and dict).
    prior = glvl.FrameMeta(prior_lat=60.45, prior_lon=22.27, prior_radius_m=500)
    assert prior == glvl.FrameMeta({"prior_lat": 60.45, "prior_lon": 22.27, "prior_radius_m": 500})
    assert prior.to_dict()["prior_radius_m"] == 500
    meta.yaw_deg = None
    assert meta.yaw_deg is None


def test_read_image_meta_from_exif_and_xmp():
    meta = glvl.read_image_meta(FRAMES / "DJI_0018.JPG")
    assert meta.rel_alt_m == pytest.approx(39.8) and meta.yaw_deg == pytest.approx(45.0)
    assert meta.focal_35mm == 20.0


def test_read_frame_meta_csv(tmp_path):
    csv = tmp_path / "meta.csv"
    csv.write_text("frame,rel_alt_m,yaw_deg\na.jpg,40,\nb.jpg,,12.5\n")
    metas = glvl.read_frame_meta_csv(csv)
    assert metas["a.jpg"] == glvl.FrameMeta(rel_alt_m=40)
    assert metas["b.jpg"] == glvl.FrameMeta(yaw_deg=12.5)
