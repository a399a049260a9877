#version 450
// Multi-bounce gather over the uncompressed transport matrix: H = T B0 with T as three fp32
// channel matrices (rows padded to a multiple of 4). One invocation per row; a dispatch sees
// its rows only (the bindings start at its first row).
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = 64) in;

layout(set = 0, binding = 0, std430) readonly buffer R { vec4 tr[]; };
layout(set = 0, binding = 1, std430) readonly buffer G { vec4 tg[]; };
layout(set = 0, binding = 2, std430) readonly buffer Bl { vec4 tb[]; };
layout(set = 0, binding = 3, std430) readonly buffer Primary { vec4 b0[]; };  // padded rows
layout(set = 0, binding = 4, std430) writeonly buffer Irradiance { vec4 h[]; };

layout(push_constant) uniform Push { GiPush push; };

void main() {
  uint local = gl_GlobalInvocationID.x;
  uint row = push.counts.z + local;
  if (row >= push.counts.x) return;
  uint quads = push.counts.y / 4u;  // padded row length / 4
  uint base = local * quads;
  vec3 sum = vec3(0);
  for (uint q = 0u; q < quads; ++q) {
    vec4 r = tr[base + q], g = tg[base + q], b = tb[base + q];
    uint j = q * 4u;
    vec3 x0 = b0[j].rgb, x1 = b0[j + 1u].rgb, x2 = b0[j + 2u].rgb, x3 = b0[j + 3u].rgb;
    sum += vec3(r.x, g.x, b.x) * x0 + vec3(r.y, g.y, b.y) * x1 + vec3(r.z, g.z, b.z) * x2 +
           vec3(r.w, g.w, b.w) * x3;
  }
  h[row] = vec4(sum, 0.0);
}
