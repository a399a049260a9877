#version 450
// The local matrix's radiosity B = e + M e with M = R - I per channel in half precision
// (passes/local_matrix/local_gather.h): each row of M scaled to its largest entry (a float per
// row and channel), 8 halves a uvec4, rows padded to a multiple of 64 slots; a dispatch covers
// the rows of one binding window from counts.y on.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = 64) in;

layout(set = 0, binding = 0, std430) readonly buffer R { uvec4 mr[]; };
layout(set = 0, binding = 1, std430) readonly buffer G { uvec4 mg[]; };
layout(set = 0, binding = 2, std430) readonly buffer B { uvec4 mb[]; };
layout(set = 0, binding = 3, std430) readonly buffer Scales { float scale[]; };  // [channel * padded + row]
layout(set = 0, binding = 4, std430) readonly buffer Emission { vec4 e[]; };     // padded slots
layout(set = 0, binding = 5, std430) writeonly buffer Radiosity { vec4 b[]; };

// counts = (slots, first row of this dispatch, padded row length, 0)
layout(push_constant) uniform Push { GiPush push; };

// The 8 halves of q times e[j .. j + 7].c, summed.
float dot8(uvec4 q, uint j, int c) {
  vec2 a = unpackHalf2x16(q.x), bb = unpackHalf2x16(q.y), cc = unpackHalf2x16(q.z), d = unpackHalf2x16(q.w);
  return a.x * e[j][c] + a.y * e[j + 1u][c] + bb.x * e[j + 2u][c] + bb.y * e[j + 3u][c] + cc.x * e[j + 4u][c] +
         cc.y * e[j + 5u][c] + d.x * e[j + 6u][c] + d.y * e[j + 7u][c];
}

void main() {
  uint local = gl_GlobalInvocationID.x;
  uint row = push.counts.y + local;
  if (row >= push.counts.x) return;
  uint P = push.counts.z, octs = P / 8u, base = local * octs;
  vec3 sum = vec3(0.0);
  for (uint q = 0u; q < octs; ++q) {
    uint j = 8u * q;
    sum += vec3(dot8(mr[base + q], j, 0), dot8(mg[base + q], j, 1), dot8(mb[base + q], j, 2));
  }
  vec3 s = vec3(scale[row], scale[P + row], scale[2u * P + row]);
  b[row] = vec4(e[row].rgb + s * sum, 0.0);
}
