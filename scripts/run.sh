#!/usr/bin/env bash
# The main job: installs what bounce needs (Debian 12), builds it, and runs the walkthrough
# headless on the built-in Cornell Box, writing out/walkthrough.png, out/walkthrough.exr,
# out/profile.json (Chrome trace) and out/graph.dot, and printing the per-pass GPU table.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
./build/apps/walkthrough/walkthrough --headless --frames 16 --out out \
  --camera-path content/camera-paths/cornell-orbit.json \
  --profile out/profile.json --dump-graph out/graph.dot "$@"
