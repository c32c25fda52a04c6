"""georef from Python: GeoMap (the brighton orthophoto), WGS 84 conversions, patches, geodesy."""

import numpy as np
import pytest

import glvl
from conftest import MAP_PATH


def test_geomap_describes_the_brighton_map(geo_map):
    # The same numbers as `glvl-localize info` prints (README).
    assert (geo_map.width, geo_map.height, geo_map.channels) == (212, 212, 3)
    assert geo_map.crs == "WGS 84 / UTM zone 15N"
    assert geo_map.crs_authority == "EPSG:32615"
    assert geo_map.resolution == pytest.approx(0.5004, abs=1e-4)
    assert geo_map.ground_resolution == pytest.approx((0.5005, 0.5003), abs=1e-4)
    extent = geo_map.extent
    assert (extent.min_lat, extent.max_lat) == pytest.approx((46.8421676, 46.8431338), abs=1e-7)
    assert (extent.min_lon, extent.max_lon) == pytest.approx((-91.9945132, -91.9931045), abs=1e-7)
    assert extent.contains(geo_map.pixel_to_wgs84(106, 106))
    assert len(geo_map.geo_transform) == 6
    assert geo_map.path == str(MAP_PATH)
    assert geo_map.tile_count == 0 and geo_map.missing_tiles == []
    assert "212 x 212 px" in repr(geo_map)


def test_pixel_wgs84_round_trip(geo_map):
    position = geo_map.pixel_to_wgs84(10.25, 20.5)
    lat, lon = position  # a LatLon unpacks
    assert (lat, lon) == (position.lat, position.lon)
    assert geo_map.wgs84_to_pixel(lat, lon) == pytest.approx((10.25, 20.5), abs=1e-6)
    assert geo_map.contains(10.25, 20.5) and not geo_map.contains(-5, 20)


def test_vectorised_conversions_match_the_scalar_ones(geo_map):
    pixels = np.array([[0, 0], [211, 0], [105.5, 99.25], [211, 211]], dtype=np.float64)
    positions = geo_map.pixels_to_wgs84(pixels)
    assert positions.shape == (4, 2) and positions.dtype == np.float64
    for (x, y), (lat, lon) in zip(pixels, positions):
        assert tuple(geo_map.pixel_to_wgs84(x, y)) == (lat, lon)
    np.testing.assert_allclose(geo_map.wgs84_to_pixels(positions), pixels, atol=1e-6)
    # Lists and integer arrays are converted.
    np.testing.assert_array_equal(geo_map.pixels_to_wgs84([[0, 0]]), positions[:1])
    with pytest.raises(ValueError, match="Nx2"):
        geo_map.pixels_to_wgs84(np.zeros((3, 3)))


def test_read_patch_returns_numpy_arrays_sharing_the_cpp_buffer(geo_map):
    image, mask = geo_map.read_patch(0, 0, 212, 212)
    assert image.shape == (212, 212, 3) and image.dtype == np.uint8
    assert mask.shape == (212, 212) and mask.dtype == np.uint8
    assert set(np.unique(mask)) == {0, 255}  # the orthophoto's alpha: no data along its edges
    assert (mask[20:190, 20:190] == 255).all() and image.std() > 10  # real pixels, not a blank
    # No copy: the arrays view the cv::Mat the C++ read returned, kept alive by a capsule.
    assert not image.flags.owndata and type(image.base).__name__ == "PyCapsule"
    assert image.flags.c_contiguous and image.flags.writeable


def test_read_patch_windows_resamples_and_masks_outside_the_map(geo_map):
    full, _ = geo_map.read_patch(0, 0, 212, 212)
    window, _ = geo_map.read_patch(50, 60, 40, 30)
    np.testing.assert_array_equal(window, full[60:90, 50:90])
    small, small_mask = geo_map.read_patch(0, 0, 212, 212, size=(53, 53))
    assert small.shape == (53, 53, 3) and small_mask.shape == (53, 53)
    _, outside = geo_map.read_patch(-10, 90, 40, 20)  # reaches 10 px past the left edge
    assert outside[:, :10].max() == 0 and outside[:, 20:].min() == 255
    with pytest.raises(ValueError):
        geo_map.read_patch(0, 0, 0, 10)


def test_geodesy():
    a, b = glvl.LatLon(46.84, -91.99), (46.85, -91.99)  # tuples are accepted as LatLon
    assert glvl.geodesic_distance(a, b) == pytest.approx(1111.6, abs=0.5)
    assert glvl.geodesic_azimuth(a, b) == pytest.approx(0.0, abs=1e-9)
    c = glvl.geodesic_destination(a, 90.0, 100.0)
    assert glvl.geodesic_distance(a, c) == pytest.approx(100.0, abs=1e-6)
    enu = glvl.LocalEnu(a)
    east, north = enu.forward(c)
    assert (east, north) == pytest.approx((100.0, 0.0), abs=1e-3)
    assert tuple(enu.reverse(east, north)) == pytest.approx(tuple(c), abs=1e-12)
    assert glvl.LatLon((1.0, 2.0)) == glvl.LatLon(lat=1.0, lon=2.0)


def test_tiling_options_accept_dicts(geo_map):
    options = glvl.TilingOptions({"size": 50, "stride": 25, "unit": "m"})
    assert (options.size, options.stride, options.unit) == (50, 25, "m")
    assert options.to_dict() == {"size": 50.0, "stride": 25.0, "unit": "m"}
    patches = glvl.tile_map(geo_map, {"size": 100, "stride": 50, "unit": "px"})
    assert [p.window for p in patches[:2]] == [(0, 0, 100, 100), (50, 0, 100, 100)]
    assert len(patches) == 16 and patches[-1].window == (112, 112, 100, 100)
    assert patches[0].contains(10, 10) and len(patches[0].corners) == 4
    assert len(glvl.tile_map(geo_map)) == 1  # 150 m patches: the 107 m map is one patch
    with pytest.raises(ValueError, match="unit"):
        glvl.TilingOptions({"unit": "feet"})
    with pytest.raises(ValueError, match="unknown key 'sizes'"):
        glvl.TilingOptions({"sizes": 3})
    options.unit = "px"
    assert options.unit == "px" and glvl.TilingOptions(size=40, stride=20, unit="px").unit == "px"
    with pytest.raises(ValueError, match="must be one of m, px"):
        options.unit = "ft"
    assert options.unit == "px"  # unchanged by the rejected name
