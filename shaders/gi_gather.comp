#version 450
// Multi-bounce gather over the block-compressed transport matrix (format:
// engine/bake/compression.h): H = T B0, one invocation per receiver row. A dispatch covers
// rows [first row, first row + dispatch size) and sees the block data from word counts.w
// on (bindings are limited to 128 MiB on some devices, so large matrices come in chunks).
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = 64) in;

layout(set = 0, binding = 0, std430) readonly buffer RowStart { uint blockRowStart[]; };
layout(set = 0, binding = 1, std430) readonly buffer Column { uint blockColumn[]; };
layout(set = 0, binding = 2, std430) readonly buffer Data { uint blockData[]; };
layout(set = 0, binding = 3, std430) readonly buffer Primary { vec4 b0[]; };  // padded to whole blocks
layout(set = 0, binding = 4, std430) writeonly buffer Irradiance { vec4 h[]; };

layout(push_constant) uniform Push { GiPush push; };

void main() {
  uint row = push.counts.z + gl_GlobalInvocationID.x;
  if (row >= push.counts.x) return;
  uint B = push.counts.y;
  uint wordsPerBlock = 2u + B * B / 4u;
  uint blockRow = row / B, inBlock = row % B;
  vec3 sum = vec3(0);
  for (uint k = blockRowStart[blockRow]; k < blockRowStart[blockRow + 1u]; ++k) {
    uint base = k * wordsPerBlock - push.counts.w;  // counts.w: first word this dispatch sees
    vec2 rg = unpackHalf2x16(blockData[base]);
    float b = unpackHalf2x16(blockData[base + 1u]).x;
    uint word = base + 2u + inBlock * (B / 4u);
    uint col = blockColumn[k] * B;
    vec3 acc = vec3(0);
    for (uint w = 0u; w < B / 4u; ++w) {
      vec4 q = vec4(unpackUnorm4x8(blockData[word + w]));  // q / 255
      q *= q;
      acc += q.x * b0[col].rgb + q.y * b0[col + 1u].rgb + q.z * b0[col + 2u].rgb + q.w * b0[col + 3u].rgb;
      col += 4u;
    }
    sum += vec3(rg, b) * acc;
  }
  h[row] = vec4(sum * push.scale.x, 0.0);
}
