#!/usr/bin/env python3
"""Writes truth_centre.csv: the ground point at each frame's centre, from the reconstruction.

truth.csv holds the camera positions from EXIF GPS. The camera is not exactly nadir: the
OpenDroneMap reconstruction (shots.geojson) has it tilted 0.8 to 2.7 degrees, so at 40 m the
ground point under the frame centre is 0.6 to 1.9 m from the camera position. This script
intersects each shot's optical axis (its rotation, OpenSfM convention: world-to-camera
rotation vector, local east-north-up) with the ground, taken flat at rel_alt_m below the camera.
It also writes the image heading (the direction of the frame's up edge, clockwise from north).
Standard library only. Usage: make_centre_truth.py SHOTS.geojson TRUTH.csv OUTPUT.csv
"""
import csv
import json
import math
import sys


def rotation_matrix(rotation_vector):
    """Rodrigues: the 3x3 matrix of an axis-angle vector."""
    theta = math.sqrt(sum(v * v for v in rotation_vector))
    kx, ky, kz = (v / theta for v in rotation_vector)
    c, s, t = math.cos(theta), math.sin(theta), 1 - math.cos(theta)
    return [
        [c + kx * kx * t, kx * ky * t - kz * s, kx * kz * t + ky * s],
        [ky * kx * t + kz * s, c + ky * ky * t, ky * kz * t - kx * s],
        [kz * kx * t - ky * s, kz * ky * t + kx * s, c + kz * kz * t],
    ]


def camera_to_world(matrix, vector):
    """R^T v: a camera-frame direction in east-north-up."""
    return [sum(matrix[r][c] * vector[r] for r in range(3)) for c in range(3)]


def main(shots_path, truth_path, output_path):
    truth = {row["frame"]: row for row in csv.DictReader(open(truth_path))}
    rows = []
    for feature in json.load(open(shots_path))["features"]:
        name = feature["properties"]["filename"]
        lon, lat, _ = feature["geometry"]["coordinates"]
        matrix = rotation_matrix(feature["properties"]["rotation"])
        axis = camera_to_world(matrix, [0, 0, 1])   # optical axis
        up = camera_to_world(matrix, [0, -1, 0])    # image up edge
        height = float(truth[name]["rel_alt_m"])
        east, north = axis[0] * height / -axis[2], axis[1] * height / -axis[2]
        # A local flat-earth step is exact to well under a millimetre over 2 m.
        metres_per_degree_lat = 111132.954 - 559.822 * math.cos(2 * math.radians(lat))
        metres_per_degree_lon = 111412.84 * math.cos(math.radians(lat))
        rows.append({
            "frame": name,
            "lat": f"{lat + north / metres_per_degree_lat:.9f}",
            "lon": f"{lon + east / metres_per_degree_lon:.9f}",
            "heading_deg": f"{math.degrees(math.atan2(up[0], up[1])) % 360:.2f}",
            "tilt_deg": f"{math.degrees(math.acos(-axis[2])):.2f}",
            "offset_from_camera_m": f"{math.hypot(east, north):.2f}",
        })
    rows.sort(key=lambda row: row["frame"])
    with open(output_path, "w", newline="") as out:
        writer = csv.DictWriter(out, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


if __name__ == "__main__":
    main(*sys.argv[1:4])
