"""The flight simulator from Python: glvl.simulate writes what glvl-simulate writes, FlightSimulator
renders the same frames in memory, and the localizer finds them where the truth says."""

import csv
import filecmp
import os
import subprocess

import pytest

import glvl
from conftest import MAP_PATH

TOOL = os.environ.get("GLVL_SIMULATE", "")
# A short clean flight low over the small brighton orthophoto (107 m across).
CONFIG = {
    "camera": {"width": 320, "height": 240},
    "flight": {"frames": 3, "altitude_min_m": 25, "altitude_max_m": 30, "path": "random_walk"},
}
FILES = ["truth.csv", "meta.csv", "camera.yaml", "config.yaml"]
FRAME_FILES = [f"frames/frame_{i:04d}.jpg" for i in range(3)]


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    output = tmp_path_factory.mktemp("simulated")
    calls = []
    report = glvl.simulate(
        glvl.GeoMap(MAP_PATH),
        output,
        CONFIG,
        preset="clean",
        progress=lambda done, total: calls.append((done, total)),
    )
    assert calls == [(1, 3), (2, 3), (3, 3)]
    return output, report


def test_simulate_writes_the_flight(simulated):
    output, report = simulated
    assert (report.frames, report.poses_off_map, report.path_ended) == (3, 0, False)
    assert "3 frames" in report.brief_report()
    for name in FILES + FRAME_FILES:
        assert (output / name).is_file(), name
    assert glvl.load_config(output / "config.yaml") == glvl.simulation_config(
        CONFIG, preset="clean"
    )
    assert glvl.Camera.load(output / "camera.yaml").width == 320


@pytest.mark.skipif(not os.access(TOOL, os.X_OK), reason="GLVL_SIMULATE does not name the tool")
def test_simulate_equals_glvl_simulate(simulated, tmp_path):
    output, _ = simulated
    subprocess.run(
        [TOOL, "--map", str(MAP_PATH), "--output", str(tmp_path), "--size", "320x240"]
        + ["--altitude", "25,30", "--path", "random_walk", "--preset", "clean", "--frames", "3"]
        + ["--quiet"],
        check=True,
        capture_output=True,
    )
    for name in FILES + FRAME_FILES:  # the same bytes
        assert filecmp.cmp(output / name, tmp_path / name, shallow=False), name


def test_flight_simulator_renders_the_same_frames_in_memory(simulated):
    output, _ = simulated
    simulator = glvl.FlightSimulator(glvl.GeoMap(MAP_PATH), CONFIG, preset="clean")
    assert simulator.camera == glvl.Camera.load(output / "camera.yaml")
    frames = list(simulator)
    assert [f.name for f in frames] == ["frame_0000.jpg", "frame_0001.jpg", "frame_0002.jpg"]
    with open(output / "truth.csv", newline="") as file:
        truth = list(csv.DictReader(file))
    for frame, row in zip(frames, truth):
        assert frame.jpeg == (output / "frames" / frame.name).read_bytes()
        assert frame.image.shape == (240, 320, 3)
        assert (f"{frame.centre.lat:.10f}", f"{frame.centre.lon:.10f}") == (row["lat"], row["lon"])
        assert f"{frame.pose.height_m:.4f}" == row["rel_alt_m"]
        assert frame.meta.rel_alt_m == pytest.approx(float(row["rel_alt_m"]), abs=1e-4)
    assert simulator.report.frames == 3


def test_localizer_finds_simulated_frames_where_the_truth_says(simulated, localizer):
    simulator = glvl.FlightSimulator(glvl.GeoMap(MAP_PATH), CONFIG, preset="clean")
    for frame in simulator:
        fix = localizer.localize(frame.image, frame.meta, simulator.camera, name=frame.name)
        assert fix.success, fix.reason
        assert glvl.geodesic_distance((fix.lat, fix.lon), frame.centre) < 1.0


def test_simulation_errors(tmp_path, geo_map):
    assert glvl.simulation_presets() == ["clean", "realistic", "hard"]
    with pytest.raises(ValueError, match="unknown key 'flihgt'; known keys: camera"):
        glvl.simulate(geo_map, tmp_path, {"flihgt": {}})
    with pytest.raises(ValueError, match="too high for the map"):
        glvl.FlightSimulator(geo_map, {"flight": {"altitude_max_m": 500}})
    with pytest.raises(ValueError, match="unknown simulation preset 'easy'"):
        glvl.simulation_config(preset="easy")
    with pytest.raises(RuntimeError, match="missing.yaml"):
        glvl.simulate(geo_map, tmp_path, tmp_path / "missing.yaml")
