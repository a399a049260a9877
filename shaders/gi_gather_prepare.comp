#version 450
// Before the compressed gather, once per frame: the primary radiosity times each column's
// colour factor, x_j = B0_j * columnColour_j, so the gather does not multiply it per row.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = 64) in;

layout(set = 0, binding = 0, std430) readonly buffer Primary { vec4 b0[]; };               // padded
layout(set = 0, binding = 1, std430) readonly buffer ColumnColour { vec4 columnColour[]; };  // padded (0)
layout(set = 0, binding = 2, std430) writeonly buffer Scaled { vec4 x[]; };                // padded

layout(push_constant) uniform Push { GiPush push; };  // counts.x = padded patch count

void main() {
  uint j = gl_GlobalInvocationID.x;
  if (j >= push.counts.x) return;
  x[j] = vec4(b0[j].rgb * columnColour[j].rgb, 0.0);
}
