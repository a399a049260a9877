#version 450
// One bounce of the classic iterative gather over F's non-zeros alone (CSR), the stronger
// baseline where F is sparse (R rays per patch leave at most R non-zeros per row):
// H = F B_in, B_out = B0 + albedo * H, like gi_bounce.comp over the dense F.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = 64) in;

layout(set = 0, binding = 0, std430) readonly buffer RowStart { uint rowStart[]; };
layout(set = 0, binding = 1) uniform usamplerBuffer entries;  // RG32UI, this dispatch's rows
layout(set = 0, binding = 2) uniform samplerBuffer bIn;
layout(set = 0, binding = 3) uniform samplerBuffer b0;
layout(set = 0, binding = 4, std430) readonly buffer Patches { GiPatch patches[]; };
layout(set = 0, binding = 5, std430) writeonly buffer Out { vec4 bOut[]; };
layout(set = 0, binding = 6, std430) writeonly buffer Irradiance { vec4 h[]; };

// counts = (rows of this dispatch, its first row, the first entry its view holds, 0)
layout(push_constant) uniform Push { GiPush push; };

#include "gi_sparse_row.glsl"

void main() {
  if (gl_GlobalInvocationID.x >= push.counts.x) return;
  uint row = push.counts.y + gl_GlobalInvocationID.x;
  vec3 sum = sparseRowTimes(row, push.counts.z, bIn);
  h[row] = vec4(sum, 0.0);
  bOut[row] = vec4(texelFetch(b0, int(row)).rgb + patches[row].albedo.rgb * sum, 0.0);
}
