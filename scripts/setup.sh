#!/usr/bin/env bash
# Installs the Debian 12 packages bounce needs. Idempotent: when everything is present it
# returns in well under a second without touching apt.
set -euo pipefail
PKGS=(
  build-essential cmake ninja-build pkg-config git
  mesa-vulkan-drivers libvulkan-dev vulkan-tools vulkan-validationlayers
  glslang-tools glslang-dev spirv-tools
  libglm-dev libglfw3-dev libembree-dev libosd-dev libtinygltf-dev nlohmann-json3-dev
  libstb-dev libopencolorio-dev libopenexr-dev libgtest-dev libbenchmark-dev
  libopenblas-dev liblapacke-dev
  xvfb xauth
)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PKGS[@]} packages present"
  exit 0
fi
echo "setup: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
