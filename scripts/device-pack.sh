#!/usr/bin/env bash
# Packs the bench program and the shared libraries it links (all but the C library's own) into
# .device/pack.tar.xz, for a machine that has a Vulkan GPU driver but none of bounce's Debian
# packages: the workplace's device tool carries it (carry: [".device"]) and
# scripts/device-check.sh runs it there. Shaders are compiled into the program; the Cornell Box
# is in content/; Sponza is copied beside the pack when ../shared has it. Run after
# scripts/build.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${BUILD_DIR:-build}/apps/bench/bench
[ -x "$bin" ] || { echo "device-pack: $bin is missing: run scripts/build.sh first" >&2; exit 1; }
stage=.device/stage
rm -rf "$stage" && mkdir -p "$stage/lib"
strip -o "$stage/bench" "$bin"
ldd "$bin" | awk '/=> \//{print $3}' |
  grep -v -E '/(libc|libm|libdl|libpthread|librt|libresolv)\.so|/ld-linux' |
  while read -r lib; do cp -L "$lib" "$stage/lib/"; done
tar -C "$stage" -cJf .device/pack.tar.xz .
rm -rf "$stage"
echo "device-pack: .device/pack.tar.xz, $(du -m .device/pack.tar.xz | cut -f1) MB"
# Sponza (20 MB) travels too where ../shared has it: the device tool carries only the
# checkout, so it goes into the ignored .device/ (never into the repository).
rm -rf .device/sponza
if [ -f ../shared/content/sponza/Sponza.gltf ]; then
  cp -r ../shared/content/sponza .device/sponza
  echo "device-pack: .device/sponza, $(du -sm .device/sponza | cut -f1) MB"
else
  echo "device-pack: no ../shared/content/sponza: device-check.sh will run the Cornell Box only"
fi
