"""Localizer.retrieve and Localizer.describe: the retrieval stage alone, as a researcher measures
retrieval recall from Python."""

import csv

import numpy as np
import pytest

import glvl
from conftest import BRIGHTON, CAMERA_PATH, FRAMES, MAP_PATH


@pytest.fixture(scope="module")
def tiled() -> glvl.Localizer:
    """The brighton orthophoto (106 m square) cut into 9 patches of 60 m every 30 m."""
    return glvl.Localizer(
        glvl.GeoMap(MAP_PATH), {"preset": "sift", "index": {"tiling": {"size": 60, "stride": 30}}}
    )


def frame(name):
    return glvl.read_image(FRAMES / name), glvl.read_image_meta(FRAMES / name)


def test_retrieve_ranks_every_patch_best_first_and_the_right_one_first(tiled):
    image, meta = frame("DJI_0024.JPG")
    ranked = tiled.retrieve(image, meta, camera=CAMERA_PATH, k=0)
    assert sorted(patch for patch, _ in ranked) == list(range(len(tiled.patches))) == list(range(9))
    scores = [score for _, score in ranked]
    assert scores == sorted(scores, reverse=True)
    assert all(-1 <= score <= 1 for score in scores)
    assert tiled.retrieve(image, meta, camera=CAMERA_PATH, k=3) == ranked[:3]
    # The known answer: the best patch holds the frame's centre (truth_centre.csv).
    truth = {row["frame"]: row for row in csv.DictReader(open(BRIGHTON / "truth_centre.csv"))}
    x, y = tiled.map.wgs84_to_pixel(
        float(truth["DJI_0024.JPG"]["lat"]), float(truth["DJI_0024.JPG"]["lon"])
    )
    assert tiled.patches[ranked[0][0]].contains(x, y)


def test_describe_gives_the_global_descriptor_retrieve_ranks_by(tiled):
    image, meta = frame("DJI_0024.JPG")
    query = tiled.describe(image, meta, camera=CAMERA_PATH)
    assert query.dtype == np.float32 and query.shape == (8192,)  # VLAD: 64 words x 128
    assert np.linalg.norm(query) == pytest.approx(1, abs=1e-5)
    assert np.array_equal(tiled.describe(image, meta, camera=CAMERA_PATH), query)
    # Another frame, another query.
    other, other_meta = frame("DJI_0031.JPG")
    assert not np.allclose(tiled.describe(other, other_meta, camera=CAMERA_PATH), query)


def test_a_frame_without_features_gets_no_ranking_and_no_query(tiled):
    _, meta = frame("DJI_0024.JPG")
    blank = np.full((480, 640), 128, dtype=np.uint8)
    assert tiled.retrieve(blank, meta) == []
    assert tiled.describe(blank, meta).shape == (0,)
    with pytest.raises(ValueError, match="image"):
        tiled.retrieve(np.zeros((10, 10), dtype=np.float32))
