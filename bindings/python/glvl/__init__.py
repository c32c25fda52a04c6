"""glvl: visual localization of drone camera frames on geo-referenced maps (the GLVL method).

    import glvl
    geo_map = glvl.GeoMap("data/brighton/map/odm_orthophoto.tif")
    localizer = glvl.Localizer(geo_map, "sift")  # a preset name, a config dict or a config file
    frame = "data/brighton/frames/DJI_0024.JPG"
    image = glvl.read_image(frame)  # HxWx3 uint8, BGR
    fix = localizer.localize(image, glvl.read_image_meta(frame), "data/brighton/camera.yaml")
    print(fix.lat, fix.lon, fix.sigma_m)  # or fix.success, fix.reason

Images are numpy uint8 arrays, HxW (gray) or HxWx3 in OpenCV's BGR channel order, passed to C++
without a copy when they are C-contiguous; pass ``rgb[..., ::-1]`` for an RGB image (numpy then
makes one contiguous copy). Arrays that glvl returns (read_image, GeoMap.read_patch) share the C++
buffer. Pixel coordinates use OpenCV's convention: (0, 0) is the centre of the top-left pixel.

Options are classes that also accept dicts (Camera, FrameMeta, TilingOptions); configs are dicts,
preset names or YAML/JSON files. Bad input or a bad config raises ValueError; a file, I/O or GDAL
failure raises RuntimeError. The GIL is released while glvl computes.

glvl.simulate() and glvl.FlightSimulator render simulated flights over a map with exact truth, as
glvl-simulate does.

Everything is implemented in the extension module glvl._core (one Bind function per C++ layer) and
re-exported here; glvl.registry lists the plugins a config can name. The built-in plugins are
registered at import.
"""

from glvl import _core, registry
from glvl._core import (
    Camera,
    CameraPose,
    Detector,
    Fix,
    FixEvidence,
    FlightSimulator,
    FrameMeta,
    FrameResult,
    GeoBounds,
    GeoMap,
    LatLon,
    LocalEnu,
    Localizer,
    Matcher,
    Patch,
    SimulatedFrame,
    SimulationReport,
    Summary,
    TilingOptions,
    config_to_yaml,
    default_preset,
    geodesic_azimuth,
    geodesic_destination,
    geodesic_distance,
    load_config,
    preset,
    presets,
    read_frame_meta_csv,
    read_image,
    read_image_meta,
    read_truth_csv,
    register_builtin_plugins,
    resolve_config,
    score_results,
    simulate,
    simulation_config,
    simulation_presets,
    summarize,
    tile_map,
    write_fixes_csv,
    write_track_geojson,
    write_track_plot,
)

__version__: str = _core.__version__

__all__ = [
    "Camera",
    "CameraPose",
    "Detector",
    "Fix",
    "FixEvidence",
    "FlightSimulator",
    "FrameMeta",
    "FrameResult",
    "GeoBounds",
    "GeoMap",
    "LatLon",
    "LocalEnu",
    "Localizer",
    "Matcher",
    "Patch",
    "SimulatedFrame",
    "SimulationReport",
    "Summary",
    "TilingOptions",
    "config_to_yaml",
    "default_preset",
    "geodesic_azimuth",
    "geodesic_destination",
    "geodesic_distance",
    "load_config",
    "preset",
    "presets",
    "read_frame_meta_csv",
    "read_image",
    "read_image_meta",
    "read_truth_csv",
    "register_builtin_plugins",
    "registry",
    "resolve_config",
    "score_results",
    "simulate",
    "simulation_config",
    "simulation_presets",
    "summarize",
    "tile_map",
    "write_fixes_csv",
    "write_track_geojson",
    "write_track_plot",
]
