#version 450
// Before the compressed gather, once per frame: the primary radiosity times each column's
// colour factor (x_j = B0_j * columnColour_j), and its sum over each block column (the term
// the blocks' offsets multiply), so the gather does neither per row.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = 64) in;

layout(set = 0, binding = 0, std430) readonly buffer Primary { vec4 b0[]; };          // padded
layout(set = 0, binding = 1, std430) readonly buffer ColumnColour { vec4 columnColour[]; };  // padded (0)
layout(set = 0, binding = 2, std430) writeonly buffer Scaled { vec4 x[]; };           // padded
layout(set = 0, binding = 3, std430) writeonly buffer BlockSums { vec4 blockSum[]; };  // one per block column

layout(push_constant) uniform Push { GiPush push; };  // counts.x = block columns, y = block size

void main() {
  uint J = gl_GlobalInvocationID.x;
  if (J >= push.counts.x) return;
  uint B = push.counts.y;
  vec3 sum = vec3(0);
  for (uint j = J * B; j < (J + 1u) * B; ++j) {
    vec3 v = b0[j].rgb * columnColour[j].rgb;
    x[j] = vec4(v, 0.0);
    sum += v;
  }
  blockSum[J] = vec4(sum, 0.0);
}
