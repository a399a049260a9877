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
// x = B0 * column colour factors and its block-column sums (gi_gather_prepare.comp).
layout(set = 0, binding = 3, std430) readonly buffer Scaled { vec4 x[]; };  // padded to whole blocks
layout(set = 0, binding = 4, std430) writeonly buffer Irradiance { vec4 h[]; };
layout(set = 0, binding = 5, std430) readonly buffer RowColour { vec4 rowColour[]; };
layout(set = 0, binding = 6, std430) readonly buffer BlockSums { vec4 blockSum[]; };

layout(push_constant) uniform Push { GiPush push; };

void main() {
  uint row = push.counts.z + gl_GlobalInvocationID.x;
  if (row >= push.counts.x) return;
  uint B = push.counts.y;
  uint wordsPerBlock = 3u + B * B / 4u;
  uint blockRow = row / B, inBlock = row % B;
  vec3 sum = vec3(0);
  for (uint k = blockRowStart[blockRow]; k < blockRowStart[blockRow + 1u]; ++k) {
    uint base = k * wordsPerBlock - push.counts.w;  // counts.w: first word this dispatch sees
    vec2 w0 = unpackHalf2x16(blockData[base]), w1 = unpackHalf2x16(blockData[base + 1u]),
         w2 = unpackHalf2x16(blockData[base + 2u]);
    vec3 scale = vec3(w0, w1.x), offset = vec3(w1.y, w2);
    uint word = base + 3u + inBlock * (B / 4u);
    uint J = blockColumn[k], col = J * B;
    vec3 acc = vec3(0);
    for (uint w = 0u; w < B / 4u; ++w) {
      vec4 q = vec4(unpackUnorm4x8(blockData[word + w]));  // q / 255
      q *= q;
      acc += q.x * x[col].rgb + q.y * x[col + 1u].rgb + q.z * x[col + 2u].rgb + q.w * x[col + 3u].rgb;
      col += 4u;
    }
    sum += scale * acc + offset * blockSum[J].rgb;
  }
  h[row] = vec4(rowColour[row].rgb * sum * push.scale.x, 0.0);
}
