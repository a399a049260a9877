#!/usr/bin/env bash
# The GPU checks that lavapipe cannot make (docs/gpu-checks.md): on a machine with a Vulkan GPU,
# runs the bench from .device/pack.tar.xz (scripts/device-pack.sh) on the Cornell Box, and on
# Sponza where the pack brought it, at about 4k and 8k patches, side by side in one run each:
#  - the multi-bounce gather against the classic gathers (dense and sparse F), K = 1, 3, 8, inf
#    (the targets: 10x at K = 3, t(8) / t(1) <= 1.1), block16 (and uncompressed on the Cornell Box);
#  - temporal radiosity at Q = 8 and 32 against the gather (the target: 50x at N >= 8k, Q = 32).
# Writes device-cornell.* and device-sponza.* (json, csv, log) to $OUT (default out/device).
# QUICK=1: small configurations (a check of the pack itself, about a minute on lavapipe).
# LIMIT_CORNELL, LIMIT_SPONZA: seconds per scene (default 200 and 300).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${OUT:-out/device}
mkdir -p "$out"
[ -f .device/pack.tar.xz ] || { echo "device-check: .device/pack.tar.xz is missing: run scripts/device-pack.sh" >&2; exit 1; }
dir=$(mktemp -d)
if command -v xz > /dev/null; then
  tar -C "$dir" -xJf .device/pack.tar.xz
else  # no xz: Python's tarfile reads it
  python3 -c 'import sys, tarfile; tarfile.open(sys.argv[1]).extractall(sys.argv[2])' .device/pack.tar.xz "$dir"
fi
export LD_LIBRARY_PATH="$dir/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
nvidia=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
if [ -z "${VK_DRIVER_FILES:-}${VK_ICD_FILENAMES:-}" ] && [ -f "$nvidia" ]; then export VK_DRIVER_FILES=$nvidia; fi
if [ -n "${QUICK:-}" ]; then
  cornell=(--patches 1024 --rays 256 --bounces 1,3 --compression block16 --samples 8 --frames 2)
  sponza=(--patches 1024 --rays 256 --bounces 3 --compression block16 --samples 8 --frames 2)
else
  cornell=(--patches 4096,8192 --rays 1024 --bounces 1,3,8,inf --compression block16,none --samples 8,32 --frames 20)
  sponza=(--patches 4096,8192 --rays 1024 --bounces 1,3,8,inf --compression block16 --samples 8,32 --frames 20)
fi
run() {  # name, seconds, bench arguments...
  local name=$1 limit=$2
  shift 2
  timeout "$limit" "$dir/bench" --methods multibounce,iterative,iterative-sparse,temporal "$@" --no-reference \
    --json "$out/device-$name.json" 2>&1 | grep --line-buffered -v -E '^[a-z][a-z ]*: [0-9]+% \(' | tee "$out/device-$name.log"
}
# The Cornell Box by its path: the program's built-in path is this machine's checkout.
run cornell "${LIMIT_CORNELL:-200}" --scene content/cornell-box.gltf --size 512x512 "${cornell[@]}" || echo "device-check: the Cornell Box run ended with status $?"
if [ -f .device/sponza/Sponza.gltf ]; then
  run sponza "${LIMIT_SPONZA:-300}" --scene .device/sponza/Sponza.gltf --size 1280x720 "${sponza[@]}" || echo "device-check: the Sponza run ended with status $?"
fi
rm -rf "$dir"
