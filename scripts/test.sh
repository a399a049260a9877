#!/usr/bin/env bash
# Installs what bounce needs (Debian 12), builds it, and runs every test with CTest
# (labels: unit, vulkan, scene, app). Vulkan tests run on lavapipe with the validation layer.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
cd build
ctest -j "$(nproc)" --output-on-failure --timeout 600
