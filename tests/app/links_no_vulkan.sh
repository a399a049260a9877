#!/usr/bin/env bash
# The CPU-only programs link no Vulkan: the path tracer (apps/reference) and the bake run on
# machines without a GPU or a Vulkan loader. Usage: links_no_vulkan.sh PROGRAM...
set -euo pipefail
for program in "$@"; do
  needed=$(readelf -d "$program" | grep NEEDED) || { echo "$program: readelf found no NEEDED entries"; exit 1; }
  if grep -qi vulkan <<<"$needed"; then
    echo "$program links Vulkan:"
    echo "$needed"
    exit 1
  fi
  echo "$program: no Vulkan among $(wc -l <<<"$needed") shared libraries"
done
