"""The GIL is released while glvl computes: Python threads keep running during a long C++ call."""

import threading
import time

import glvl
from conftest import CAMERA_PATH, FRAMES, MAP_PATH


def test_python_runs_while_localize_many_computes(geo_map):
    localizer = glvl.Localizer(geo_map, "sift")
    frames = sorted(FRAMES.glob("*.JPG"))[-8:]  # frames that localize: about 0.1 s each
    done = threading.Event()
    elapsed = []

    def localize():
        start = time.perf_counter()
        localizer.localize_many(frames, camera=CAMERA_PATH)  # one C++ call
        elapsed.append(time.perf_counter() - start)
        done.set()

    worker = threading.Thread(target=localize)
    # The longest pause of this Python loop while the worker is in C++: were the GIL held for
    # the call, it would last the whole call. Timed from before the start, so that a call that
    # took the GIL at once is caught too.
    longest_gap, last = 0.0, time.perf_counter()
    worker.start()
    while not done.is_set():
        now = time.perf_counter()
        longest_gap, last = max(longest_gap, now - last), now
    worker.join()
    assert elapsed and elapsed[0] > 0.3  # long enough to tell
    assert longest_gap < elapsed[0] / 2, (longest_gap, elapsed[0])


def test_localizers_can_be_built_and_used_from_several_threads():
    results = {}

    def run(name):
        localizer = glvl.Localizer(glvl.GeoMap(MAP_PATH), "orb")
        results[name] = localizer.localize_file(FRAMES / name, camera=CAMERA_PATH)

    threads = [threading.Thread(target=run, args=(n,)) for n in ("DJI_0024.JPG", "DJI_0031.JPG")]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    serial = glvl.Localizer(glvl.GeoMap(MAP_PATH), "orb")
    for name, fix in results.items():
        expected = serial.localize_file(FRAMES / name, camera=CAMERA_PATH)
        assert (fix.success, fix.lat, fix.lon) == (expected.success, expected.lat, expected.lon)
