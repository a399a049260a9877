#version 450
// The first bounce where the compressed matrix leaves it out (CompressedMatrix::
// firstBounceSeparate: its blocks encode T - F): H += F B0 over F's non-zeros, after the
// gather (or the temporal estimate) wrote the blocks' part of H.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = 64) in;

layout(set = 0, binding = 0, std430) readonly buffer RowStart { uint rowStart[]; };
layout(set = 0, binding = 1) uniform usamplerBuffer entries;  // RG32UI, this dispatch's rows
layout(set = 0, binding = 2) uniform samplerBuffer b0;
layout(set = 0, binding = 3, std430) buffer Irradiance { vec4 h[]; };

// counts = (rows of this dispatch, its first row, the first entry its view holds, 0)
layout(push_constant) uniform Push { GiPush push; };

#include "gi_sparse_row.glsl"

void main() {
  if (gl_GlobalInvocationID.x >= push.counts.x) return;
  uint row = push.counts.y + gl_GlobalInvocationID.x;
  h[row] = vec4(h[row].rgb + sparseRowTimes(row, push.counts.z, b0), 0.0);
}
