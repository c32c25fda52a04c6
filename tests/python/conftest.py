"""Fixtures for the glvl Python tests: the bundled brighton data and objects built from it.

CTest runs these with PYTHONPATH pointing at the package assembled in the build tree
(<build>/bindings/python), GLVL_SOURCE_DIR at the repository, and GLVL_LOCALIZE at the built
glvl-localize tool.
"""

import os
import pathlib

import pytest

import glvl

SOURCE_DIR = pathlib.Path(
    os.environ.get("GLVL_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2])
)
BRIGHTON = SOURCE_DIR / "data" / "brighton"
MAP_PATH = BRIGHTON / "map" / "odm_orthophoto.tif"
FRAMES = BRIGHTON / "frames"
CAMERA_PATH = BRIGHTON / "camera.yaml"
TRUTH_PATH = BRIGHTON / "truth.csv"


@pytest.fixture(scope="session")
def geo_map() -> glvl.GeoMap:
    return glvl.GeoMap(MAP_PATH)


@pytest.fixture(scope="session")
def localizer(geo_map: glvl.GeoMap) -> glvl.Localizer:
    """The default preset on the brighton orthophoto (the index builds in well under a second)."""
    return glvl.Localizer(geo_map, "sift")


@pytest.fixture(scope="session")
def camera() -> glvl.Camera:
    return glvl.Camera.load(CAMERA_PATH)


@pytest.fixture(scope="session")
def frame_image() -> "object":
    """DJI_0024.JPG, 450 x 800 BGR, a frame that localizes."""
    return glvl.read_image(FRAMES / "DJI_0024.JPG")
