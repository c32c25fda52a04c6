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


def test_one_localizer_serves_several_threads_at_once():
    # One localizer (its index built once) shared by four threads, each tracking a flight and
    # localizing single frames at the same time: every result is the serial one.
    localizer = glvl.Localizer(glvl.GeoMap(MAP_PATH), "sift")
    frames = sorted(FRAMES.glob("*.JPG"))[-6:]

    def key(results):
        return [(r.frame, r.source, r.map_status, r.fix.success, r.fix.lat, r.fix.lon)
                for r in results]

    serial_flight = key(localizer.localize_many(frames, camera=CAMERA_PATH))
    serial_frame = localizer.localize_file(frames[0], camera=CAMERA_PATH)
    outcomes, errors = [], []

    def run():
        try:
            flight = key(localizer.localize_many(frames, camera=CAMERA_PATH))
            frame = localizer.localize_file(frames[0], camera=CAMERA_PATH)
            outcomes.append((flight, (frame.success, frame.lat, frame.lon)))
        except Exception as error:  # reported below, with the thread's failure
            errors.append(error)

    threads = [threading.Thread(target=run) for _ in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert errors == []
    assert len(outcomes) == 4
    for flight, frame in outcomes:
        assert flight == serial_flight
        assert frame == (serial_frame.success, serial_frame.lat, serial_frame.lon)
    assert any(source == "odometry" for _, source, *_ in serial_flight)  # it was tracked
