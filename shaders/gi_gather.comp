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
// x = B0 * column colour factors (gi_gather_prepare.comp).
layout(set = 0, binding = 3, std430) readonly buffer Scaled { vec4 x[]; };  // padded to whole blocks
layout(set = 0, binding = 4, std430) writeonly buffer Irradiance { vec4 h[]; };
layout(set = 0, binding = 5, std430) readonly buffer RowColour { vec4 rowColour[]; };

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
    uint col = blockColumn[k] * B;
    vec3 accU = vec3(0), accT = vec3(0);  // sum u x and sum t x, u = t^2, t = q / 255
    for (uint w = 0u; w < B / 4u; ++w) {
      vec4 t = vec4(unpackUnorm4x8(blockData[word + w]));
      vec4 u = t * t;
      vec3 x0 = x[col].rgb, x1 = x[col + 1u].rgb, x2 = x[col + 2u].rgb, x3 = x[col + 3u].rgb;
      accU += u.x * x0 + u.y * x1 + u.z * x2 + u.w * x3;
      accT += t.x * x0 + t.y * x1 + t.z * x2 + t.w * x3;
      col += 4u;
    }
    sum += scale * accU + offset * accT;
  }
  h[row] = vec4(rowColour[row].rgb * sum * push.scale.x, 0.0);
}
