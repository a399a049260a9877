#version 450
// The local matrix's radiosity B = R e, per channel a dense row of the resolvent R_c
// (passes/local_matrix/local_gather.h): rows padded to a multiple of 64 slots, read 4 at a
// time; a dispatch covers the rows of one binding window from counts.y on.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = 64) in;

layout(set = 0, binding = 0, std430) readonly buffer R { vec4 rr[]; };
layout(set = 0, binding = 1, std430) readonly buffer G { vec4 rg[]; };
layout(set = 0, binding = 2, std430) readonly buffer B { vec4 rb[]; };
layout(set = 0, binding = 3, std430) readonly buffer Emission { vec4 e[]; };  // padded slots
layout(set = 0, binding = 4, std430) writeonly buffer Radiosity { vec4 b[]; };

// counts = (slots, first row of this dispatch, padded row length, 0)
layout(push_constant) uniform Push { GiPush push; };

void main() {
  uint local = gl_GlobalInvocationID.x;
  uint row = push.counts.y + local;
  if (row >= push.counts.x) return;
  uint quads = push.counts.z / 4u, base = local * quads;
  vec3 sum = vec3(0.0);
  for (uint q = 0u; q < quads; ++q) {
    vec4 r = rr[base + q], g = rg[base + q], bl = rb[base + q];
    uint j = 4u * q;
    sum += vec3(r.x, g.x, bl.x) * e[j].rgb + vec3(r.y, g.y, bl.y) * e[j + 1u].rgb +
           vec3(r.z, g.z, bl.z) * e[j + 2u].rgb + vec3(r.w, g.w, bl.w) * e[j + 3u].rgb;
  }
  b[row] = vec4(sum, 0.0);
}
