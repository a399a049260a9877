#version 450
// The vertex gather (engine/bake/form_factors.h, computeVertexGather): each render vertex
// sums its sparse row over the patches' radiosity B, E_v = sum_j (count_vj / R) B_j, the
// per-vertex indirect irradiance forward shading multiplies by the pixel's albedo (in place
// of gi spread's blend of patch H). An entry is one word: the patch in bits 0..21, the ray
// count in bits 22..31 (kVertexGatherPatchBits). Entries and B are read through texel buffers:
// on lavapipe a texel fetch at addresses that differ between invocations is one vectorised
// gather, where a storage-buffer load is a loop over the SIMD lanes.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = 64) in;

layout(set = 0, binding = 0, std430) readonly buffer RowStart { uint rowStart[]; };
layout(set = 0, binding = 1) uniform usamplerBuffer entries;  // R32_UINT, this dispatch's rows
layout(set = 0, binding = 2) uniform samplerBuffer b;         // RGBA32F, B per patch
layout(set = 0, binding = 3, std430) writeonly buffer Indirect { vec4 indirect[]; };

// counts = (vertices of this dispatch, its first vertex, the first entry its view holds, 0),
// scale.x = 1 / rays. Rows larger than one view come in chunks of whole rows.
layout(push_constant) uniform Push { GiPush push; };

void main() {
  if (gl_GlobalInvocationID.x >= push.counts.x) return;
  uint v = push.counts.y + gl_GlobalInvocationID.x;
  vec3 sum = vec3(0);
  int end = int(rowStart[v + 1u] - push.counts.z);
  for (int k = int(rowStart[v] - push.counts.z); k < end; ++k) {
    uint e = texelFetch(entries, k).r;
    sum += float(e >> 22) * texelFetch(b, int(e & 0x3fffffu)).rgb;
  }
  indirect[v] = vec4(sum * push.scale.x, 0.0);
}
