#!/usr/bin/env bash
# The accuracy-vs-time sweep end to end on a tiny Cornell bake and a tiny reference: it must
# exit 0 and write benchmark records (docs/bench-records.md) for both methods with the fields
# docs/measurements.md's tables and the targets use, the CSV, the HTML report with its images,
# and a reference cache that the second run loads instead of rendering; bad input (and a
# damaged cache) must be reported.
set -euo pipefail
bench=$1 out=$2
rm -rf "$out"; mkdir -p "$out"
tiny=(--scene cornell-box --quick --patches 200 --rays 128 --frames 2 --size 64x64 --reference-spp 8
      --reference-cache "$out/cache" --store-cache "$out/stores")
"$bench" "${tiny[@]}" --vertex-gather 0,32 --local-patches 128 --json "$out/bench.json" --report "$out/report" \
  | tee "$out/log.txt"
grep -q "not cached; rendered 8 spp" "$out/log.txt"
json="$out/bench.json"
test -s "$json"
for key in '"bounce_version"' '"device"' '"cpu"' '"records"' '"summary"' '"method": "multibounce"' \
    '"method": "iterative"' '"gi_ms"' '"frame_ms"' '"pass_ms"' '"gi bounce 3"' '"gi_bytes"' '"bake_s"' \
    '"rel_error_mean"' '"rel_error_energy"' '"compression_ratio_inf"' '"iterative_k3_over_multibounce_k3"' \
    '"method": "iterative-sparse"' '"iterative_sparse_gather_k3_over_multibounce_gather_k3"' '"form_factor_entries"' \
    '"bounces": "inf"' '"ssim"' '"ssim_indirect"' '"psnr"' '"rel_mse"' '"ssim_direct"' '"pareto": true' \
    '"references"' '"method": "temporal"' '"lag_frames"' '"flicker"' '"multibounce_over_temporal_q32"' '"gather_over_temporal_q32"' '"flicker_forced"'; do
  grep -q "$key" "$json" || { echo "bench.json lacks $key"; exit 1; }
done
# Every SSIM is a number in (0, 1]: a harness that stopped comparing would write 1 or nothing.
python3 - "$json" <<'PY'
import json, sys
doc = json.load(open(sys.argv[1]))
recs = doc["records"]
# K 1,3,8,inf x (block16, none) + iterative K 1,3,8 (dense and sparse F) + temporal Q 8, 32
# (on block16 K=inf) + the vertex gather on block16 K=inf + the local matrix along the orbit
assert len(recs) == 18, len(recs)
# The local matrix: 128 of the box's patches, exact operator, filled before the walk; SSIM at the 3 sampled frames. (Stalls are not asserted: under a loaded
# CI machine the frame thread's bookkeeping can pass 2 ms; the record says how often.)
local = [r for r in recs if r["method"] == "local"]
assert len(local) == 1, local
l = local[0]
assert l["params"]["local_patches"] == 128 and l["params"]["ops_budget"] == 64, l["params"]
assert l["frames"] == 8 and l["sampled_frames"] == [2, 4, 6] and len(l["ssim_frames"]) == 3, l
assert l["ssim"] == min(l["ssim_frames"]) and l["bake_s"]["store"] > 0 and l["gi_ms"] > 0
assert l["updates"] >= 1 and l["update_ms"] > 0 and l["rebuild_ms"] > 0 and l["drift_max"] < 1e-9, l
assert l["fill_frames"] >= 1 and l["fill_s"] > 0 and l["stream_lag_frames"] <= 8, l
assert "gi local gather" in l["pass_ms"] and "gi gather" not in l["pass_ms"], l["pass_ms"]
# The classic gather over F's non-zeros computes what the dense one does: the same images.
dense = {r["params"]["bounces"]: r for r in recs if r["method"] == "iterative"}
sparse = {r["params"]["bounces"]: r for r in recs if r["method"] == "iterative-sparse"}
assert sorted(dense) == sorted(sparse) == [1, 3, 8], (sorted(dense), sorted(sparse))
for k in dense:
    assert abs(dense[k]["ssim"] - sparse[k]["ssim"]) < 1e-4, (k, dense[k]["ssim"], sparse[k]["ssim"])
    assert sparse[k]["gi_bytes"] < dense[k]["gi_bytes"] and sparse[k]["form_factor_entries"] > 0
    assert "gi bounce %d" % k in sparse[k]["pass_ms"]
vg = [r for r in recs if r["params"].get("vertex_gather_rays") == 32]
assert len(vg) == 1 and vg[0]["params"]["bounces"] == "inf" and vg[0]["params"]["compression"] == "block16", vg
assert "gi vertex gather" in vg[0]["pass_ms"] and "gi spread" not in vg[0]["pass_ms"], vg[0]["pass_ms"]
assert vg[0]["vertex_gather_entries"] > 0 and vg[0]["bake_s"]["vertex gather"] > 0
temporal = [r for r in recs if r["method"] == "temporal"]
assert [r["params"]["Q"] for r in temporal] == [8, 32], temporal
for r in temporal:
    assert r["params"]["bounces"] == "inf" and r["params"]["compression"] == "block16"
    assert 1 <= r["lag_frames"] <= 16 and len(r["lag_error"]) == 18   # w 0.9: settles in 10 frames
    assert r["flicker_forced"] > 0 and r["settling_change"] > 0 and r["steady_error"] > 0
    assert r["moving_error"] > 0
    assert r["flicker"] == 0, "under static light the settled pass must stop (no change at all)"
    assert 0 < r["alias_table_bytes"] < r["matrix_bytes"]
# More samples, less error (Q 32 against 8: about half; a broken estimator would not scale).
assert temporal[1]["steady_error"] < 0.8 * temporal[0]["steady_error"], temporal
for r in recs:
    for k in ("ssim", "ssim_indirect", "ssim_linear", "ssim_indirect_linear", "ssim_direct"):
        assert 0.0 < r[k] <= 1.0, (k, r[k])
    assert r["ssim"] < 0.999, "an 8-spp reference cannot match this closely"
    assert 0.1 < r["indirect_energy_ratio"] < 2.0, r["indirect_energy_ratio"]
    assert r["gi_ms"] > 0 and r["frame_ms"] >= r["gi_ms"]
    for key in ("full", "error", "indirect", "error_indirect"):
        assert r["images"][key].endswith(".png")
# More bounces carry more of the reference's bounced light (one bounce misses about half here).
ratio = {r["params"]["bounces"]: r["indirect_energy_ratio"] for r in recs if r["method"] == "multibounce"}
assert ratio[1] < ratio[3] < ratio["inf"] <= 1.1, ratio
front = [r for r in recs if r["pareto"]]
assert front, "no Pareto record"
for a in front:   # no Pareto record is dominated by another record
    for b in recs:
        assert not (b["gi_ms"] < a["gi_ms"] and b["ssim"] > a["ssim"]), (a, b)
PY
csv="$out/bench.csv"
head -1 "$csv" | grep -q '^scene,method,patches,.*,gi_ms,frame_ms,gi_bytes,.*,ssim,.*,ssim_indirect,'
test "$(wc -l < "$csv")" -eq 19
html="$out/report/index.html"
for key in '<svg' 'Pareto front' 'full image SSIM' 'indirect-only SSIM' 'reference.png' '_error.png' '<table'; do
  grep -q "$key" "$html" || { echo "index.html lacks $key"; exit 1; }
done
for img in $(grep -o "cornell-box/[A-Za-z0-9_-]*\.png" "$html" | sort -u); do
  test -s "$out/report/$img" || { echo "the report links a missing image $img"; exit 1; }
done
# A second run loads the cached reference; a damaged cache is reported and rendered again.
"$bench" "${tiny[@]}" --methods multibounce --bounces 1 --json "$out/again.json" | tee "$out/log2.txt"
grep -q "cached reference loaded" "$out/log2.txt"
for f in "$out"/cache/*/full.exr; do echo garbage > "$f"; done
"$bench" "${tiny[@]}" --methods multibounce --bounces 1 --json "$out/again.json" | tee "$out/log3.txt"
grep -q "unusable (.*full.exr" "$out/log3.txt"
# More samples continue the cached render (samples 8..11); fewer use the cached ones.
"$bench" "${tiny[@]}" --reference-spp 12 --methods multibounce --bounces 1 --json "$out/more.json" | tee "$out/log4.txt"
grep -q "cached with 8 spp, continued; rendered 4 spp .*(12 in all)" "$out/log4.txt"
"$bench" "${tiny[@]}" --methods multibounce --bounces 1 --json "$out/again.json" | tee "$out/log5.txt"
grep -q "cached reference loaded (12 spp)" "$out/log5.txt"
python3 - "$out/more.json" <<'PY'
import json, sys
ref = json.load(open(sys.argv[1]))["references"]["cornell-box"]
assert ref["spp"] == 12 and ref["rendered_spp"] == 4 and ref["half_spp"] == 6, ref
assert 0.0 < ref["self_ssim_half"] < 0.99, ref   # two 6-spp halves: noisy, never identical
PY
# The form factors' noise: the light of fewer rays against the most rays' falls as rays grow.
"$bench" --scene cornell-box --patches 200 --rays 64,256,1024 --bounces inf --compression none --methods multibounce \
  --no-reference --frames 1 --size 32x32 --json "$out/noise.json" | tee "$out/noise.txt"
grep -q "form-factor noise, 64 rays against 1024" "$out/noise.txt"
python3 - "$out/noise.json" <<'PY'
import json, sys
noise = {r["rays_per_patch"]: r for r in json.load(open(sys.argv[1]))["form_factor_noise"]}
assert sorted(noise) == [64, 256], sorted(noise)
for r in noise.values():
    assert r["against_rays"] == 1024 and r["bounces"] == "inf", r
    assert 0 < r["scene_light"]["mean"] < 1 and 0 < r["random_light"]["mean"] < 1, r
assert noise[64]["scene_light"]["mean"] > 1.3 * noise[256]["scene_light"]["mean"], noise
assert noise[64]["random_light"]["mean"] > 1.3 * noise[256]["random_light"]["mean"], noise
PY
# The first bounce outside the matrix against inside, side by side: the separate record adds
# the pass and counts F's entries in its bytes; both stay close to the uncompressed matrix.
"$bench" --scene cornell-box --patches 200 --rays 128 --bounces inf --compression block16 \
  --first-bounce separate,in-matrix --sender-samples on,off --methods multibounce --no-reference --frames 1 \
  --size 32x32 --json "$out/first.json" | tee "$out/first.txt"
python3 - "$out/first.json" <<'PY'
import json, sys
recs = json.load(open(sys.argv[1]))["records"]
block = [r for r in recs if r["params"].get("compression") == "block16"]
assert all(r["patch_samples"] == 8 for r in recs), [r.get("patch_samples") for r in recs]
key = lambda r: (r["params"]["first_bounce"], r["params"].get("sender_samples"))
assert sorted(map(key, block), key=str) == sorted([("separate", True), ("separate", False), ("in-matrix", None)], key=str), \
    [key(r) for r in block]
by = {key(r): r for r in block}
sep, inm, senders = by[("separate", False)], by[("in-matrix", None)], by[("separate", True)]
# The sender samples: more entries than F, the same pass, the same blocks.
assert senders["sender_form_factor_entries"] > 0 and "gi first bounce" in senders["pass_ms"], senders
assert senders["matrix_blocks"] == sep["matrix_blocks"] and senders["gi_bytes"] > sep["gi_bytes"]
assert sep["first_bounce_separate"] and not inm["first_bounce_separate"]
assert "gi first bounce" in sep["pass_ms"] and "gi first bounce" not in inm["pass_ms"], (sep["pass_ms"], inm["pass_ms"])
assert sep["matrix_bytes"] > 0 and inm["matrix_bytes"] > 0
for r in (sep, inm):
    assert 0 < r["rel_error_mean"] < 0.05, r["rel_error_mean"]
PY
if "$bench" --first-bounce sideways --json "$out/x.json" 2> "$out/err.txt"; then
  echo "--first-bounce sideways was accepted"; exit 1
fi
grep -q -- "--first-bounce: first bounce 'sideways'" "$out/err.txt"
if "$bench" --sender-samples maybe --json "$out/x.json" 2> "$out/err.txt"; then
  echo "--sender-samples maybe was accepted"; exit 1
fi
grep -q -- "--sender-samples: 'maybe' is not on or off" "$out/err.txt"
if "$bench" --patch-samples 65 --json "$out/x.json" 2> "$out/err.txt"; then
  echo "--patch-samples 65 was accepted"; exit 1
fi
grep -q -- "--patch-samples 65: expected a number in 1\.\.64" "$out/err.txt"
if "$bench" --scene cornell-box --methods frobnicate --json "$out/x.json" 2> "$out/err.txt"; then
  echo "an unknown method was accepted"; exit 1
fi
grep -q "unknown method 'frobnicate'" "$out/err.txt"
if "$bench" --scene "$out/no-such.gltf" --json "$out/x.json" --no-reference 2> "$out/err.txt"; then
  echo "a missing scene was accepted"; exit 1
fi
grep -q "no-such.gltf" "$out/err.txt"
if "$bench" --bounces 0 --json "$out/x.json" 2> "$out/err.txt"; then
  echo "--bounces 0 was accepted"; exit 1
fi
grep -q -- "--bounces 0: expected a number in 1..16" "$out/err.txt"
echo "bench ok"
