// Body of the spread of patch irradiance to render vertices: each vertex blends up to 4
// patches (weights from the bake), giving the per-vertex indirect irradiance forward shading
// multiplies by the pixel's albedo. gi_spread.comp reads H from a uniform buffer (up to 4096
// patches: on lavapipe a uniform load at differing addresses is a gather, a storage load a loop
// over the SIMD lanes), gi_spread_wide.comp (BOUNCE_SPREAD_H_STORAGE) from a storage buffer.
#include "shared.h"

layout(local_size_x = 64) in;

layout(set = 0, binding = 0, std430) readonly buffer Weights { GiVertexWeights weights[]; };
#ifdef BOUNCE_SPREAD_H_STORAGE
layout(set = 0, binding = 1, std430) readonly buffer Irradiance { vec4 h[]; };
#else
layout(set = 0, binding = 1, std140) uniform Irradiance { vec4 h[4096]; };  // 64 KiB bound
#endif
layout(set = 0, binding = 2, std430) writeonly buffer Indirect { vec4 indirect[]; };

layout(push_constant) uniform Push { GiPush push; };  // counts.x = vertices

void main() {
  uint v = gl_GlobalInvocationID.x;
  if (v >= push.counts.x) return;
  GiVertexWeights w = weights[v];
  vec3 e = w.weights.x * h[w.patches.x].rgb + w.weights.y * h[w.patches.y].rgb +
           w.weights.z * h[w.patches.z].rgb + w.weights.w * h[w.patches.w].rgb;
  indirect[v] = vec4(e, 0.0);
}
