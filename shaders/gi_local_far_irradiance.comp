#version 450
// The far field's incident irradiance (engine/local/far_field.h): every patch outside the
// local set gets H_j = sum_c F_jc B_c over its far row, and its bounced light b_j = rho_j H_j,
// which the next far-field bounce (and the boundary term) reads; members keep their exact H.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = 64) in;

layout(set = 0, binding = 0, std430) readonly buffer Members { uint member[]; };  // per scene patch: 1 in the set
layout(set = 0, binding = 1, std430) readonly buffer RowStart { uint rowStart[]; };
layout(set = 0, binding = 2, std430) readonly buffer Rows { uvec2 rows[]; };  // cluster, F bits
layout(set = 0, binding = 3, std430) readonly buffer Clusters { vec4 cluster[]; };
layout(set = 0, binding = 4, std430) buffer Irradiance { vec4 h[]; };  // per scene patch
layout(set = 0, binding = 5, std430) readonly buffer Patches { GiPatch patches[]; };
layout(set = 0, binding = 6, std430) buffer Bounced { vec4 bounced[]; };  // per scene patch

// counts = (scene patches, 0, 0, 0)
layout(push_constant) uniform Push { GiPush push; };

void main() {
  uint j = gl_GlobalInvocationID.x;
  if (j >= push.counts.x || member[j] != 0u) return;
  vec3 sum = vec3(0.0);
  for (uint k = rowStart[j]; k < rowStart[j + 1u]; ++k) {
    uvec2 r = rows[k];
    sum += uintBitsToFloat(r.y) * cluster[r.x].rgb;
  }
  h[j] = vec4(sum, 0.0);
  bounced[j] = vec4(patches[j].albedo.rgb * sum, 0.0);
}
