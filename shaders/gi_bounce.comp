#version 450
// One bounce of the classic iterative gather (the baseline the multi-bounce matrix replaces):
// H = F B_in over the dense form-factor matrix (one channel: F is colourless), then
// B_out = B0 + albedo * H. K of these in a row give H = T_K B0.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = 64) in;

layout(set = 0, binding = 0, std430) readonly buffer F { vec4 f[]; };  // this dispatch's rows
layout(set = 0, binding = 1, std430) readonly buffer In { vec4 bIn[]; };  // padded rows
layout(set = 0, binding = 2, std430) readonly buffer Primary { vec4 b0[]; };
layout(set = 0, binding = 3, std430) readonly buffer Patches { GiPatch patches[]; };
layout(set = 0, binding = 4, std430) writeonly buffer Out { vec4 bOut[]; };
layout(set = 0, binding = 5, std430) writeonly buffer Irradiance { vec4 h[]; };

layout(push_constant) uniform Push { GiPush push; };

void main() {
  uint local = gl_GlobalInvocationID.x;
  uint row = push.counts.z + local;
  if (row >= push.counts.x) return;
  uint quads = push.counts.y / 4u;
  uint base = local * quads;
  vec3 sum = vec3(0);
  for (uint q = 0u; q < quads; ++q) {
    vec4 w = f[base + q];
    uint j = q * 4u;
    sum += w.x * bIn[j].rgb + w.y * bIn[j + 1u].rgb + w.z * bIn[j + 2u].rgb + w.w * bIn[j + 3u].rgb;
  }
  h[row] = vec4(sum, 0.0);
  bOut[row] = vec4(b0[row].rgb + patches[row].albedo.rgb * sum, 0.0);
}
