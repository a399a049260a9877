#version 450
// The local matrix's primary radiosity per slot (passes/local_matrix/local_gather.h):
//   g_s = sum over the member's row outside the set of F (B0_j + b_j)   (the boundary term)
//   e_s = B0_p + rho_s g_s                                               (what R multiplies)
// b_j: the bounced light patch j had when it last was a member (0 before). A free slot gets 0.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = 64) in;

layout(set = 0, binding = 0, std430) readonly buffer Slots { uint patchOf[]; };  // 0xffffffff: free
layout(set = 0, binding = 1, std430) readonly buffer Albedo { vec4 albedo[]; };  // per slot
layout(set = 0, binding = 2, std430) readonly buffer OutsideStart { uint outsideStart[]; };
layout(set = 0, binding = 3, std430) readonly buffer Outside { uvec2 outside[]; };  // patch, F bits
layout(set = 0, binding = 4, std430) readonly buffer Primary { vec4 b0[]; };        // per scene patch
layout(set = 0, binding = 5, std430) readonly buffer Bounced { vec4 bounced[]; };   // per scene patch
layout(set = 0, binding = 6, std430) writeonly buffer Emission { vec4 e[]; };       // per slot
layout(set = 0, binding = 7, std430) writeonly buffer Boundary { vec4 g[]; };       // per slot

// counts = (slots, boundary on, 0, 0)
layout(push_constant) uniform Push { GiPush push; };

void main() {
  uint s = gl_GlobalInvocationID.x;
  if (s >= push.counts.x) return;
  uint p = patchOf[s];
  if (p == 0xffffffffu) {
    e[s] = vec4(0.0);
    g[s] = vec4(0.0);
    return;
  }
  vec3 sum = vec3(0.0);
  if (push.counts.y != 0u)
    for (uint k = outsideStart[s]; k < outsideStart[s + 1u]; ++k) {
      uvec2 o = outside[k];
      sum += uintBitsToFloat(o.y) * (b0[o.x].rgb + bounced[o.x].rgb);
    }
  g[s] = vec4(sum, 0.0);
  e[s] = vec4(b0[p].rgb + albedo[s].rgb * sum, 0.0);
}
