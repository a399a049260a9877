#!/usr/bin/env bash
# The GI benchmark end to end on a tiny Cornell bake: it must exit 0 and write benchmark
# records (../shared/design/bench-records.md) for both methods with the fields the README's
# tables and the targets use; bad input must fail with a message.
set -euo pipefail
bench=$1 out=$2
rm -rf "$out"; mkdir -p "$out"
"$bench" --scene cornell-box --quick --patches 200 --rays 128 --frames 2 --size 64x64 \
  --json "$out/bench.json" | tee "$out/log.txt"
json="$out/bench.json"
test -s "$json"
for key in '"bounce_version"' '"device"' '"cpu"' '"records"' '"summary"' '"method": "multibounce"' \
    '"method": "iterative"' '"gi_ms"' '"frame_ms"' '"pass_ms"' '"gi bounce 3"' '"gi_bytes"' '"bake_s"' \
    '"rel_error_mean"' '"rel_error_energy"' '"compression_ratio_inf"' '"iterative_k3_over_multibounce_k3"' \
    '"bounces": "inf"'; do
  grep -q "$key" "$json" || { echo "bench.json lacks $key"; exit 1; }
done
if "$bench" --scene cornell-box --methods frobnicate --json "$out/x.json" 2> "$out/err.txt"; then
  echo "an unknown method was accepted"; exit 1
fi
grep -q "unknown method 'frobnicate'" "$out/err.txt"
if "$bench" --scene "$out/no-such.gltf" --json "$out/x.json" 2> "$out/err.txt"; then
  echo "a missing scene was accepted"; exit 1
fi
grep -q "no-such.gltf" "$out/err.txt"
echo "bench ok"
