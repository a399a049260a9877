#!/usr/bin/env bash
# Window + swapchain under Xvfb: a few frames through a resize and a minimise (iconify)
# with validation on; must exit 0 with no validation messages.
set -euo pipefail
wt=$1 out=$2
rm -rf "$out"; mkdir -p "$out"
"$wt" --validation --frames 12 --size 200x150 --profile "$out/profile.json" --test-window-events
grep -q '"name": *"display"' "$out/profile.json"
echo "window walkthrough ok"
