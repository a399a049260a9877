#!/usr/bin/env bash
# Headless walkthrough of the Cornell Box along a camera path with validation: must exit 0,
# write the PNG, the EXR and the profile, and the profile must time every pass that ran.
set -euo pipefail
wt=$1 out=$2 path=$3
rm -rf "$out"; mkdir -p "$out"
"$wt" --headless --validation --frames 4 --size 160x160 --camera-path "$path" --out "$out" \
  --profile "$out/profile.json" --dump-graph "$out/graph.dot" | tee "$out/log.txt"
test -s "$out/walkthrough.png"
test -s "$out/walkthrough.exr"
for pass in "shadow maps" forward display "readback display"; do
  grep -q "\"name\": *\"$pass\"" "$out/profile.json" || { echo "profile lacks pass '$pass'"; exit 1; }
  grep -q "^$pass " "$out/log.txt" || { echo "summary table lacks pass '$pass'"; exit 1; }
done
# Shadow maps ran once (static light), forward every frame.
grep -E "^shadow maps +1 " "$out/log.txt"
grep -E "^forward +4 " "$out/log.txt"
grep -q "digraph" "$out/graph.dot"
echo "headless walkthrough ok"
