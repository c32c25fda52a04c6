#!/usr/bin/env bash
# Installs the build tree into a temporary prefix, builds a consumer project with
# find_package(glvl), and checks that it runs. Usage: find_package_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build="$1"; source="$2"
work="$(mktemp -d)"; trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" > /dev/null
cmake -S "$source/tests/install/consumer" -B "$work/consumer" -G Ninja \
  -DCMAKE_PREFIX_PATH="$work/prefix" -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build "$work/consumer" > /dev/null
output="$("$work/consumer/consumer" "$source/data/brighton/map/odm_orthophoto.tif")"
echo "consumer printed: $output"
[ "$output" = "0.50 m/px" ]
# The bundled models are installed, and found there through GLVL_MODEL_DIR.
models="$work/prefix/share/glvl/models"
[ -f "$models/xfeat.onnx" ] && [ -f "$models/xfeat.yaml" ] && [ -f "$models/LICENSE-xfeat" ]
output="$(GLVL_MODEL_DIR="$models" "$work/consumer/consumer" --dnn)"
echo "consumer printed: $output"
[ "$output" = "xfeat: 64-d descriptors" ]
