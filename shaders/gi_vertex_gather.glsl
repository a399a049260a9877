// Body of the vertex gather (engine/bake/form_factors.h, computeVertexGather): each render
// vertex sums its sparse row over the patches' radiosity B, E_v = sum_j (count_vj / R) B_j,
// the per-vertex indirect irradiance forward shading multiplies by the pixel's albedo (in
// place of gi spread's blend of patch H). An entry is one word: the patch in bits 0..21, the
// ray count in bits 22..31. gi_vertex_gather.comp reads B from a uniform buffer (up to 4096
// patches, a gather on lavapipe), gi_vertex_gather_wide.comp (BOUNCE_VERTEX_GATHER_B_STORAGE)
// from a storage buffer.
#include "shared.h"

layout(local_size_x = 64) in;

layout(set = 0, binding = 0, std430) readonly buffer RowStart { uint rowStart[]; };
layout(set = 0, binding = 1, std430) readonly buffer Entries { uint entries[]; };
#ifdef BOUNCE_VERTEX_GATHER_B_STORAGE
layout(set = 0, binding = 2, std430) readonly buffer Radiosity { vec4 b[]; };
#else
layout(set = 0, binding = 2, std140) uniform Radiosity { vec4 b[4096]; };  // 64 KiB bound
#endif
layout(set = 0, binding = 3, std430) writeonly buffer Indirect { vec4 indirect[]; };

// counts = (vertices of this dispatch, its first vertex, the first entry its binding holds, 0),
// scale.x = 1 / rays. Rows larger than one binding come in chunks of whole rows.
layout(push_constant) uniform Push { GiPush push; };

void main() {
  if (gl_GlobalInvocationID.x >= push.counts.x) return;
  uint v = push.counts.y + gl_GlobalInvocationID.x;
  vec3 sum = vec3(0);
  for (uint k = rowStart[v] - push.counts.z; k < rowStart[v + 1u] - push.counts.z; ++k) {
    uint e = entries[k];
    sum += float(e >> 22) * b[e & 0x3fffffu].rgb;  // form_factors.h: kVertexGatherPatchBits
  }
  indirect[v] = vec4(sum * push.scale.x, 0.0);
}
