#!/usr/bin/env bash
# Headless walkthrough of the Cornell Box along a camera path with validation: must exit 0,
# write the PNG, the EXR and the profile, and the profile must time every pass that ran.
set -euo pipefail
wt=$1 out=$2 path=$3
rm -rf "$out"; mkdir -p "$out"
"$wt" --headless --validation --frames 4 --patches 256 --rays 256 --bake "$out/cornell.bounce-bake" --size 160x160 --camera-path "$path" --out "$out" \
  --profile "$out/profile.json" --dump-graph "$out/graph.dot" | tee "$out/log.txt"
test -s "$out/walkthrough.png"
test -s "$out/walkthrough.exr"
for pass in "shadow maps" "gi inject" "gi gather" "gi spread" forward display "readback display"; do
  grep -q "\"name\": *\"$pass\"" "$out/profile.json" || { echo "profile lacks pass '$pass'"; exit 1; }
  grep -q "^$pass " "$out/log.txt" || { echo "summary table lacks pass '$pass'"; exit 1; }
done
# Shadow maps and the GI passes ran once (static light), forward every frame.
grep -E "^shadow maps +1 " "$out/log.txt"
grep -E "^gi inject +1 " "$out/log.txt"
grep -E "^gi gather +1 " "$out/log.txt"
grep -E "^forward +4 " "$out/log.txt"
grep -q "digraph" "$out/graph.dot"
# A moving light (camera path light keyframes): shadows and GI follow it on every frame.
"$wt" --headless --validation --frames 5 --size 96x96 --patches 256 --rays 256 --bake "$out/cornell.bounce-bake" \
  --camera-path "$(dirname "$path")/cornell-light.json" --out "$out/light" 2>&1 | tee "$out/light.txt"
grep -q "cornell.bounce-bake: loaded" "$out/light.txt"  # the bake of the first run is reused
grep -E "^shadow maps +5 " "$out/light.txt"
grep -E "^gi gather +5 " "$out/light.txt"
# Temporal GI (--gi temporal, default --blend 0.9): under a static light the passes run while
# the estimate settles (the walkthrough prints the frame count), then stop; with the moving
# light they run on every frame. Same bake as the first run.
"$wt" --headless --validation --frames 14 --size 64x64 --patches 256 --rays 256 --bake "$out/cornell.bounce-bake" \
  --gi temporal --camera-path "$path" --out "$out/temporal" 2>&1 | tee "$out/temporal.txt"
grep -q "cornell.bounce-bake: loaded" "$out/temporal.txt"
settle=$(sed -n 's/.*settles in \([0-9]*\) frames.*/\1/p' "$out/temporal.txt")
test "$settle" -gt 1 && test "$settle" -lt 14 || { echo "temporal GI: settle frames '$settle' not in 2..13"; exit 1; }
for pass in "gi inject" "gi temporal prep" "gi temporal" "gi spread"; do
  grep -E "^$pass +$settle " "$out/temporal.txt" || { echo "temporal GI: '$pass' did not run $settle times"; exit 1; }
done
grep -E "^forward +14 " "$out/temporal.txt"
if grep -q "^gi gather" "$out/temporal.txt"; then echo "--gi temporal ran the gather"; exit 1; fi
"$wt" --headless --validation --frames 5 --size 64x64 --patches 256 --rays 256 --bake "$out/cornell.bounce-bake" \
  --gi temporal --camera-path "$(dirname "$path")/cornell-light.json" --out "$out/temporal-light" 2>&1 | tee "$out/temporal-light.txt"
for pass in "gi inject" "gi temporal" "gi spread"; do
  grep -E "^$pass +5 " "$out/temporal-light.txt" || { echo "temporal GI, moving light: '$pass' did not run 5 times"; exit 1; }
done
# The classic gather over F's non-zeros, 3 bounces per frame, with validation: its passes run
# once under the static light and the gather does not.
"$wt" --headless --validation --frames 3 --size 64x64 --patches 256 --rays 256 --bake "$out/cornell.bounce-bake" \
  --gi iterative-sparse --iterative-bounces 3 --camera-path "$path" --out "$out/sparse" 2>&1 | tee "$out/sparse.txt"
grep -q "iterative-sparse, 3 bounces per frame" "$out/sparse.txt"
for pass in "gi inject" "gi bounce 1" "gi bounce 3" "gi spread"; do
  grep -E "^$pass +1 " "$out/sparse.txt" || { echo "--gi iterative-sparse: '$pass' did not run once"; exit 1; }
done
if grep -q "^gi gather" "$out/sparse.txt"; then echo "--gi iterative-sparse ran the gather"; exit 1; fi
# --gi auto (the default) with one bounce and few rays per patch: F's non-zeros weigh less
# than the matrix, so the classic gather over them runs, not the gather.
"$wt" --headless --validation --frames 2 --size 64x64 --patches 1024 --rays 64 --bounces 1 \
  --bake "$out/cornell-k1.bounce-bake" --camera-path "$path" --out "$out/auto" 2>&1 | tee "$out/auto.txt"
grep -q "gi auto: iterative-sparse" "$out/auto.txt"
grep -E "^gi bounce 1 +1 " "$out/auto.txt" || { echo "--gi auto: 'gi bounce 1' did not run once"; exit 1; }
if grep -q "^gi gather" "$out/auto.txt"; then echo "--gi auto ran the gather where F is cheaper"; exit 1; fi
# The local matrix (--gi local) with half the box's patches in the set, with validation: the
# store is baked, then loaded; the local passes run on the frames that stream a new operator
# (the first at least), not on every frame; no global bake is made.
"$wt" --headless --validation --frames 6 --size 64x64 --patches 256 --rays 256 --gi local --local-patches 128 \
  --local-swaps 64 --store "$out/cornell.bounce-store" --camera-path "$path" --out "$out/local" 2>&1 | tee "$out/local.txt"
grep -q "cornell.bounce-store: not found, baking" "$out/local.txt"
grep -q "gi: local matrix, 128 of" "$out/local.txt"
for pass in "gi inject" "gi local stream" "gi local emission" "gi local gather" "gi local irradiance" "gi spread"; do
  grep -E "^$pass +[1-6] " "$out/local.txt" || { echo "--gi local: '$pass' did not run"; exit 1; }
done
if grep -q "^gi gather" "$out/local.txt"; then echo "--gi local ran the global gather"; exit 1; fi
"$wt" --headless --validation --frames 2 --size 64x64 --patches 256 --rays 256 --gi local --local-patches 128 \
  --store "$out/cornell.bounce-store" --out "$out/local2" 2>&1 | tee "$out/local2.txt"
grep -q "cornell.bounce-store: loaded" "$out/local2.txt"
test -s "$out/local2/walkthrough.png"
# Without GI: no bake, no GI passes.
"$wt" --headless --frames 2 --size 64x64 --gi off --out "$out/nogi" | tee "$out/nogi.txt"
if grep -q "^gi " "$out/nogi.txt"; then echo "--gi off ran GI passes"; exit 1; fi
echo "headless walkthrough ok"
