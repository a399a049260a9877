#version 450
// The patches' radiosity for the vertex gather: B = B0 + rho H (padding rows 0), read by
// gi_vertex_gather*.comp.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = 64) in;

layout(set = 0, binding = 0, std430) readonly buffer Primary { vec4 b0[]; };
layout(set = 0, binding = 1, std430) readonly buffer Irradiance { vec4 h[]; };
layout(set = 0, binding = 2, std430) readonly buffer Patches { GiPatch patches[]; };
layout(set = 0, binding = 3, std430) writeonly buffer Radiosity { vec4 b[]; };

layout(push_constant) uniform Push { GiPush push; };  // counts.x = patches, y = rows written

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= push.counts.y) return;
  b[i] = i < push.counts.x ? vec4(b0[i].rgb + patches[i].albedo.rgb * h[i].rgb, 0.0) : vec4(0.0);
}
