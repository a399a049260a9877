#version 450
// The far field's cluster radiosity (engine/local/far_field.h): per cluster of consecutive
// patches, the area-weighted mean of B0 + b (b: the bounced light a patch had when last in the
// local set, this frame's for members).
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = 64) in;

layout(set = 0, binding = 0, std430) readonly buffer Area { float area[]; };        // per scene patch
layout(set = 0, binding = 1, std430) readonly buffer Primary { vec4 b0[]; };        // per scene patch
layout(set = 0, binding = 2, std430) readonly buffer Bounced { vec4 bounced[]; };   // per scene patch
layout(set = 0, binding = 3, std430) writeonly buffer Clusters { vec4 cluster[]; };  // per cluster

// counts = (clusters, patches per cluster, scene patches, 0)
layout(push_constant) uniform Push { GiPush push; };

void main() {
  uint c = gl_GlobalInvocationID.x;
  if (c >= push.counts.x) return;
  uint first = c * push.counts.y, end = min(first + push.counts.y, push.counts.z);
  vec3 sum = vec3(0.0);
  float total = 0.0;
  for (uint k = first; k < end; ++k) {
    sum += area[k] * (b0[k].rgb + bounced[k].rgb);
    total += area[k];
  }
  cluster[c] = vec4(total > 0.0 ? sum / total : vec3(0.0), 0.0);
}
