#version 450
// The local matrix's incident irradiance per member (passes/local_matrix/local_gather.h):
//   H_p = g_s + sum over the member's row inside the set of F B_t,
// written at the member's scene patch, and its bounced light b_p = max(B_s - B0_p, 0), which
// stays there once the patch leaves the set (the boundary term reads it; so does H, which
// keeps a departed patch lit with its last value).
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = 64) in;

layout(set = 0, binding = 0, std430) readonly buffer Slots { uint patchOf[]; };  // 0xffffffff: free
layout(set = 0, binding = 1, std430) readonly buffer RowStart { uint rowStart[]; };
layout(set = 0, binding = 2, std430) readonly buffer Rows { uvec2 rows[]; };  // slot, F bits
layout(set = 0, binding = 3, std430) readonly buffer Radiosity { vec4 b[]; };  // per slot
layout(set = 0, binding = 4, std430) readonly buffer Boundary { vec4 g[]; };   // per slot
layout(set = 0, binding = 5, std430) readonly buffer Primary { vec4 b0[]; };   // per scene patch
layout(set = 0, binding = 6, std430) buffer Irradiance { vec4 h[]; };          // per scene patch
layout(set = 0, binding = 7, std430) buffer Bounced { vec4 bounced[]; };       // per scene patch

// counts = (slots, 0, 0, 0)
layout(push_constant) uniform Push { GiPush push; };

void main() {
  uint s = gl_GlobalInvocationID.x;
  if (s >= push.counts.x) return;
  uint p = patchOf[s];
  if (p == 0xffffffffu) return;
  vec3 sum = g[s].rgb;
  for (uint k = rowStart[s]; k < rowStart[s + 1u]; ++k) {
    uvec2 r = rows[k];
    sum += uintBitsToFloat(r.y) * b[r.x].rgb;
  }
  h[p] = vec4(sum, 0.0);
  bounced[p] = vec4(max(b[s].rgb - b0[p].rgb, vec3(0.0)), 0.0);
}
