#!/usr/bin/env bash
# python/pip_install: `pip install SOURCE_DIR` into a fresh virtual environment (scikit-build-core
# building the project's CMake tree), then, outside the source tree, import glvl from it, open the
# bundled brighton map and print its resolution.
# Usage: pip_install_test.sh SOURCE_DIR BUILD_DIR PYTHON
# The CMake build folder (BUILD_DIR/pip-build) and pip's cache (BUILD_DIR/pip-cache) are kept, so
# that a second run rebuilds nothing and downloads nothing; the first takes a few minutes.
set -euo pipefail
source="$1"; build="$2"; python="$3"
work="$(mktemp -d)"; trap 'rm -rf "$work"' EXIT
unset PYTHONPATH  # the package must come from the virtual environment, not the build tree

# pip retries an unreachable index for minutes; fail at once with a message that says why.
index="${PIP_INDEX_URL:-https://pypi.org/simple}"
"$python" - "$index" <<'PY'
import sys
import urllib.request

index = sys.argv[1]
try:
    urllib.request.urlopen(index.rstrip("/") + "/scikit-build-core/", timeout=15).close()
except Exception as error:
    sys.exit(
        f"python/pip_install: cannot reach the package index {index} ({error}). "
        "`pip install .` downloads scikit-build-core and numpy from it: connect to the network, "
        "set PIP_INDEX_URL to a reachable mirror, or skip this test (ctest -E python/pip_install)."
    )
PY

"$python" -m venv "$work/venv"
export PIP_CACHE_DIR="$build/pip-cache" PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_DEFAULT_TIMEOUT=30
export CMAKE_BUILD_PARALLEL_LEVEL="${CMAKE_BUILD_PARALLEL_LEVEL:-2}"
start=$SECONDS
if ! "$work/venv/bin/pip" install --retries 1 --config-settings=build-dir="$build/pip-build" \
    "$source" > "$work/pip.log" 2>&1; then
  tail -n 60 "$work/pip.log"
  echo "python/pip_install: pip install $source failed (log above)"
  exit 1
fi
echo "pip install took $((SECONDS - start)) s"

cd "$work"
"$work/venv/bin/python" - "$source/data/brighton/map/odm_orthophoto.tif" <<'PY'
import pathlib
import sys

import glvl

package = pathlib.Path(glvl.__file__).parent
assert package.is_relative_to(sys.prefix), f"glvl imported from {package}, not the venv"
assert (package / "_core.pyi").is_file() and (package / "py.typed").is_file(), "stubs not shipped"
geo_map = glvl.GeoMap(sys.argv[1])
image, mask = geo_map.read_patch(0, 0, 16, 16)
assert image.shape == (16, 16, 3)
print(f"glvl {glvl.__version__} from {package}: {geo_map.resolution:.2f} m/px")
PY
