#version 450
// Temporal radiosity (engine/bake/temporal.h; alias_table.h for the tables): per patch i,
// Q samples of its row of the block-compressed matrix - a block by the row's alias table, a
// column inside it by the decoded entries' weights - estimate (T y)_i, and
//   H_t = (1 - a) H_{t-1} + est(T y),   y = B0_t - (1 - a) B0_{t-1}  (gi_temporal_prep.comp).
// One invocation per row; a dispatch covers rows [first row, ...) and sees the block data
// from word counts.w on and the alias entries from sampling.w on (bindings are limited in
// size, so large matrices come in chunks). The arithmetic that decides which column a sample
// takes is `precise` (no contraction) and written like the CPU reference's, so both make the
// same choices.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "gi_chroma.glsl"

layout(local_size_x = 64) in;

layout(set = 0, binding = 0, std430) readonly buffer RowStart { uint blockRowStart[]; };
layout(set = 0, binding = 1, std430) readonly buffer Column { uint blockColumn[]; };
layout(set = 0, binding = 2, std430) readonly buffer Data { uint blockData[]; };  // GPU layout (shared.h)
layout(set = 0, binding = 3, std430) readonly buffer RowColour { vec4 rowColour[]; };
layout(set = 0, binding = 4, std430) readonly buffer RowWeight { float rowWeight[]; };
layout(set = 0, binding = 5, std430) readonly buffer Tables { uvec2 tables[]; };  // threshold, alias
layout(set = 0, binding = 6, std430) readonly buffer Gathered { vec4 y[]; };      // padded, times column colours
layout(set = 0, binding = 7, std430) readonly buffer State { vec4 state[]; };     // control at P
layout(set = 0, binding = 8, std430) readonly buffer Previous { vec4 hPrevious[]; };
layout(set = 0, binding = 9, std430) writeonly buffer Current { vec4 hCurrent[]; };
layout(set = 0, binding = 10, std430) writeonly buffer Irradiance { vec4 h[]; };

layout(push_constant) uniform Push { GiTemporalPush push; };

// The random streams of engine/bake/temporal.cpp.
uint hash(uint x) {
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return x;
}

// B is 16 or 8, a constant once inlined (main), so the loops over a row's codes unroll.
void sampleRow(uint B) {
  uint row = push.counts.z + gl_GlobalInvocationID.x;
  uint n = push.counts.x;
  if (row >= n) return;
  uint Q = push.sampling.x, P = push.extra.x;
  bool history = push.extra.y != 0u;
  float keep = 1.0 - state[P].x;
  vec3 est = vec3(0.0);
  float R = rowWeight[row];
  uint r = row / B, first = blockRowStart[r], K = blockRowStart[r + 1u] - first;
  if (R != 0.0 && K != 0u) {
    uint tableBase = B * first + (row - r * B) * K - push.sampling.w;
    uint key = hash(push.sampling.y ^ 0xa511e9b3u);
    key = hash(key ^ row);
    key = hash(key ^ (push.sampling.z * 0x9e3779b9u + 0x632be5abu));
    uint wordsPerBlock = BOUNCE_GPU_BLOCK_WORDS(B), inBlock = row % B;  // the gather's GPU layout
    vec3 rc = rowColour[row].rgb;
    float g = push.params.x;
    const float inv255 = uintBitsToFloat(0x3b808081u);  // float(1 / 255), as in the CPU decode
    vec3 acc = vec3(0.0);
    for (uint s = 0u; s < Q; ++s) {
      uint r1 = hash(key + (3u * s) * 0x85ebca6bu), r2 = hash(key + (3u * s + 1u) * 0x85ebca6bu),
           r3 = hash(key + (3u * s + 2u) * 0x85ebca6bu);
      uint slot, lo;
      umulExtended(r1, K, slot, lo);
      uvec2 entry = tables[tableBase + slot];
      if (r2 >= entry.x) slot = entry.y;
      uint block = first + slot;
      uint base = block * wordsPerBlock - push.counts.w;
      vec2 w0 = unpackHalf2x16(blockData[base]), w1 = unpackHalf2x16(blockData[base + 1u]),
           w2 = unpackHalf2x16(blockData[base + 2u]);
      vec3 scale = vec3(w0, w1.x), offset = vec3(w1.y, w2);
      // The weights w of the row's B entries (alias_table.h): codes and block map.
      precise float S = (0.2126 * abs(scale.x) + 0.7152 * abs(scale.y)) + 0.0722 * abs(scale.z);
      precise float O = (0.2126 * abs(offset.x) + 0.7152 * abs(offset.y)) + 0.0722 * abs(offset.z);
      uint col0 = blockColumn[block] * B;
      uint codeWord = base + BOUNCE_GPU_BLOCK_CODE_WORD + inBlock * BOUNCE_BLOCK_ROW_CODE_WORDS(B);
      uint codes[4];  // the row's B codes (B / 4 words)
      for (uint k = 0u; k < BOUNCE_BLOCK_ROW_CODE_WORDS(B); ++k) codes[k] = blockData[codeWord + k];
      // Two passes without local arrays or breaks (lavapipe runs 8 rows per SIMD group; a
      // divergent early exit or a dynamically indexed array costs more than the arithmetic):
      // the total, then the first entry whose running sum passes the target.
      precise float total = 0.0;
      for (uint e = 0u; e < B; ++e) {
        uint code = (codes[e / 4u] >> (8u * (e % 4u))) & 0xffu;
        precise float t = float(code) * inv255;
        precise float u = t * t;
        precise float shape = S * u + O * t;
        total += shape;
      }
      if (!(total > 0.0)) continue;
      precise float target = float(r3 >> 8u) * (1.0 / 16777216.0) * total;
      uint pick = 0u, last = 0u;
      bool found = false;
      float pickWeight = 0.0, lastWeight = 0.0;
      precise float cum = 0.0;
      for (uint e = 0u; e < B; ++e) {
        uint code = (codes[e / 4u] >> (8u * (e % 4u))) & 0xffu;
        precise float t = float(code) * inv255;
        precise float u = t * t;
        precise float shape = S * u + O * t;
        precise float wv = shape;
        cum += wv;
        bool positive = wv > 0.0;
        last = positive ? e : last;
        lastWeight = positive ? wv : lastWeight;
        bool take = !found && positive && target < cum;
        pick = take ? e : pick;
        pickWeight = take ? wv : pickWeight;
        found = found || take;
      }
      if (!found) {  // the target rounded up to the total: the last entry of positive weight
        pick = last;
        pickWeight = lastWeight;
      }
      // The chosen entry, decoded exactly (its column colour is in y).
      uint code = (codes[pick / 4u] >> (8u * (pick % 4u))) & 0xffu;
      precise float t = float(code) * inv255;
      precise float u = t * t;
      precise vec3 mapped = scale * u + offset * t;
      vec3 chroma = blockRowChroma(blockData[base + BOUNCE_GPU_BLOCK_CHROMA_WORD(B) + inBlock / 4u], inBlock);
      precise vec3 v = (rc * g) * (mapped * chroma);
      acc += (v / pickWeight) * y[col0 + pick].rgb;
    }
    est = acc * (R / float(Q));
  }
  vec3 result = history ? keep * hPrevious[row].rgb + est : est;
  hCurrent[row] = vec4(result, 0.0);
  h[row] = vec4(result, 0.0);
}

void main() {
  if (push.counts.y == 16u)
    sampleRow(16u);
  else
    sampleRow(8u);
}
