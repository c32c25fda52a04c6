"""The README's Python example runs and localizes the frame within a few metres."""

import re
import subprocess
import sys

from conftest import SOURCE_DIR


def test_readme_example_prints_lat_lon_and_error():
    script = SOURCE_DIR / "tests" / "python" / "readme_example.py"
    output = subprocess.run(
        [sys.executable, str(script)], cwd=SOURCE_DIR, capture_output=True, text=True, check=True
    ).stdout
    match = re.fullmatch(
        r"lat (46\.84\d+)  lon (-91\.99\d+)  sigma ([\d.]+) m  error ([\d.]+) m\n", output
    )
    assert match, output
    assert float(match.group(4)) < 5.0
