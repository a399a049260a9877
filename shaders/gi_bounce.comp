#version 450
// One bounce of the classic iterative gather (the baseline the multi-bounce matrix replaces):
// H = F B_in over the dense form-factor matrix (one channel: F is colourless), then
// B_out = B0 + albedo * H. K of these in a row give H = T_K B0.
// F, B_in and B0 are read through uniform texel buffers, like the compressed gather's blocks:
// on lavapipe a storage-buffer load is a loop over the SIMD lanes even where every lane reads
// the same B_in entry, a texel fetch one vectorised gather (4.6x faster here: Cornell 4.2k
// patches, 45 -> 9.8 ms per bounce), so the baseline gets the same care as the method.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = 64) in;

layout(set = 0, binding = 0) uniform samplerBuffer f;    // this dispatch's rows, 4 entries a texel
layout(set = 0, binding = 1) uniform samplerBuffer bIn;  // padded rows
layout(set = 0, binding = 2) uniform samplerBuffer b0;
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
    vec4 w = texelFetch(f, int(base + q));
    int j = int(q * 4u);
    sum += w.x * texelFetch(bIn, j).rgb + w.y * texelFetch(bIn, j + 1).rgb + w.z * texelFetch(bIn, j + 2).rgb +
           w.w * texelFetch(bIn, j + 3).rgb;
  }
  h[row] = vec4(sum, 0.0);
  bOut[row] = vec4(texelFetch(b0, int(row)).rgb + patches[row].albedo.rgb * sum, 0.0);
}
