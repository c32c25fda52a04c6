"""A frame localized from Python equals glvl-localize's result for the same frame and config.

Same code, same seed, same numbers: the fixes are compared at the precision fixes.csv prints, and
localize_many's outputs are compared with the tool's files. GLVL_LOCALIZE names the built tool
(CTest sets it).
"""

import csv
import json
import os
import pathlib
import shutil
import subprocess
from typing import Dict, Optional, Tuple

import pytest

import glvl
from conftest import CAMERA_PATH, FRAMES, MAP_PATH, TRUTH_PATH

TOOL = os.environ.get("GLVL_LOCALIZE", "")
pytestmark = pytest.mark.skipif(
    not os.access(TOOL, os.X_OK), reason="GLVL_LOCALIZE does not name the glvl-localize tool"
)

# A frame that gets no fix (too few inliers) and two that localize; with ORB the integrity check
# does not trust DJI_0024's fit (26 inliers bunched together), which is compared too.
FRAME_NAMES = ["DJI_0018.JPG", "DJI_0024.JPG", "DJI_0031.JPG"]
SUCCESS = {"preset-sift": ["0", "1", "1"], "orb-dict": ["0", "0", "1"]}
# The CLI's --config file and the same config as a Python dict.
CONFIGS: Dict[str, Tuple[Optional[Dict[str, object]], Optional[str]]] = {
    "preset-sift": (None, "sift"),
    "orb-dict": (
        {"preset": "orb", "detector": {"max_features": 3000}, "ransac": {"seed": 7}},
        None,
    ),
}


def fixes_csv_fields(fix: glvl.Fix, error_m: float) -> dict:
    """The columns of a cold-start fixes.csv row, formatted as WriteFixesCsv formats them."""
    if fix.success:
        values = dict(
            lat=f"{fix.lat:.9f}",
            lon=f"{fix.lon:.9f}",
            heading_deg=f"{fix.heading_deg:.2f}",
            sigma_m=f"{fix.sigma_m:.3f}",
            pl_m=f"{fix.pl_m:.3f}",
            confidence=f"{fix.confidence:.4f}",
            error_m=f"{error_m:.3f}",
        )
    else:
        values = dict(lat="", lon="", heading_deg="", sigma_m="", pl_m="", error_m="")
        values["confidence"] = f"{fix.confidence:.4f}" if fix.rejected else ""
    return dict(values, inliers=str(fix.inliers), success=str(int(fix.success)), reason=fix.reason)


def read_fixes(path: pathlib.Path) -> dict:
    with open(path, newline="") as file:
        return {row["frame"]: row for row in csv.DictReader(file)}


def run_cli(work: pathlib.Path, frames: pathlib.Path, config_name: str, *extra: str) -> dict:
    """glvl-localize run on the frames into work/<output>; its fixes.csv rows by frame."""
    config, preset = CONFIGS[config_name]
    output = work / ("cli-cold" if extra else "cli")
    command = [TOOL, "run", "--map", str(MAP_PATH), "--frames", str(frames)]
    command += ["--camera", str(CAMERA_PATH), "--truth", str(TRUTH_PATH)]
    command += ["--output", str(output), *extra]
    if preset:
        command += ["--preset", preset]
    if config:
        config_path = work / "run.json"
        config_path.write_text(json.dumps(config))  # JSON is YAML
        command += ["--config", str(config_path)]
    subprocess.run(command, check=True, capture_output=True)
    return read_fixes(output / "fixes.csv")


@pytest.fixture(scope="module", params=sorted(CONFIGS))
def cli_run(request, tmp_path_factory):
    """glvl-localize run on FRAME_NAMES, tracked (the default) and cold (--no-tracking):
    (config name, frames folder, tracked output folder, tracked rows, cold rows)."""
    work = tmp_path_factory.mktemp(request.param)
    frames = work / "frames"
    frames.mkdir()
    for name in FRAME_NAMES:
        shutil.copy2(FRAMES / name, frames / name)  # EXIF/XMP travel with the file
    rows = run_cli(work, frames, request.param)
    cold = run_cli(work, frames, request.param, "--no-tracking")
    assert sorted(rows) == sorted(cold) == FRAME_NAMES
    assert [cold[name]["success"] for name in FRAME_NAMES] == SUCCESS[request.param]
    assert {row["source"] for row in cold.values()} <= {"map", "none"}
    assert {row["map_status"] for row in cold.values()} == {""}
    if request.param == "orb-dict":
        assert cold["DJI_0024.JPG"]["reason"].startswith("not trusted: confidence 0.")
        assert 0 < float(cold["DJI_0024.JPG"]["confidence"]) < 0.9
    # Tracked, the first frame that localizes starts the track; the frames are far apart
    # (brighton's photos), so each later one is searched after a failed motion or by its own fit.
    first = SUCCESS[request.param].index("1")
    assert rows[FRAME_NAMES[first]]["map_status"] == "track started"
    assert rows[FRAME_NAMES[first]]["lat"] == cold[FRAME_NAMES[first]]["lat"]
    return request.param, frames, work / "cli", rows, cold


def python_localizer(config_name: str) -> glvl.Localizer:
    config, preset = CONFIGS[config_name]
    return glvl.Localizer(glvl.GeoMap(MAP_PATH), config if config else preset)


def test_localize_equals_the_cli_frame_by_frame(cli_run):
    config_name, frames, _, _, rows = cli_run
    localizer = python_localizer(config_name)
    truth = glvl.read_truth_csv(TRUTH_PATH)
    for name in FRAME_NAMES:
        path = frames / name
        # What the tool does per frame: imread in colour, EXIF/XMP metadata, the camera file.
        image = glvl.read_image(path)
        fix = localizer.localize(image, glvl.read_image_meta(path), CAMERA_PATH, name=name)
        error_m = glvl.geodesic_distance((fix.lat, fix.lon), truth[name])
        expected = {key: rows[name][key] for key in fixes_csv_fields(fix, error_m)}
        assert fixes_csv_fields(fix, error_m) == expected, name
        # localize_file does the reading itself.
        again = localizer.localize_file(path, camera=glvl.Camera.load(CAMERA_PATH))
        assert fixes_csv_fields(again, error_m) == expected, name
        assert fix.rejected == rows[name]["reason"].startswith("not trusted"), name
        # The evidence comes along, as a class and in to_dict().
        if fix.success:
            assert 0.9 <= fix.confidence <= 1 and fix.pl_m > fix.sigma_m > 0, name
            assert fix.to_dict()["pl_m"] == fix.pl_m, name
            assert fix.evidence.log10_nfa < 0, name
            assert 0 < fix.evidence.inlier_ratio <= 1, name
            assert fix.to_dict()["evidence"] == fix.evidence.to_dict(), name
            assert again.evidence.to_dict() == fix.evidence.to_dict(), name


def test_localize_many_writes_what_the_cli_writes(cli_run, tmp_path):
    config_name, frames, cli_output, rows, cold = cli_run
    localizer = python_localizer(config_name)
    output = tmp_path / "python"
    results = localizer.localize_many(
        frames, camera=CAMERA_PATH, truth_csv=TRUTH_PATH, output=output
    )
    assert [r.frame for r in results] == FRAME_NAMES
    for result in results:
        assert result.has_truth
        expected = rows[result.frame]
        assert expected["source"] == result.source
        assert expected["map_status"] == result.map_status
        if result.fix.success:
            assert expected["lat"] == f"{result.fix.lat:.9f}"
            assert expected["sigma_m"] == f"{result.fix.sigma_m:.3f}"
            assert expected["error_m"] == f"{result.error_m:.3f}"
        if result.map_fix.success:
            assert expected["map_lat"] == f"{result.map_fix.lat:.9f}"
            assert expected["map_error_m"] == f"{result.map_error_m:.3f}"
    # Cold, each result is its own map fix, as the CLI's --no-tracking rows.
    for result in localizer.localize_many(frames, camera=CAMERA_PATH, tracking=False):
        assert result.source == ("map" if result.fix.success else "none")
        assert cold[result.frame]["lat"] == (f"{result.fix.lat:.9f}" if result.fix.success else "")
        assert result.map_fix.lat == result.fix.lat and result.map_status == ""
    # The same files, but for the wall-clock times.
    python_rows = read_fixes(output / "fixes.csv")
    for name in FRAME_NAMES:
        del python_rows[name]["time_s"], rows[name]["time_s"]
    assert python_rows == rows
    for name in ("config.yaml", "track.geojson", "track.png"):
        assert (output / name).read_bytes() == (cli_output / name).read_bytes(), name
    python_summary = json.loads((output / "summary.json").read_text())
    cli_summary = json.loads((cli_output / "summary.json").read_text())
    for summary in (python_summary, cli_summary):
        for key in ("median_time_s", "mean_time_s", "index_time_s"):
            del summary[key]
    assert python_summary == cli_summary
    summary = glvl.summarize(results)
    assert (summary.frames, summary.localized) == (3, SUCCESS[config_name].count("1"))
    assert summary.rejected == cli_summary["rejected"] == SUCCESS[config_name].count("0") - 1
    assert f"{summary.ale_m:.4f}" == f"{cli_summary['ale_m']:.4f}"
