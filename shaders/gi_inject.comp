#version 450
// Light injection: primary radiosity per patch, B0 = albedo * mean direct irradiance over the
// patch's sample points (same lights and shadow maps as forward shading) + emission; for the
// compressed gather also x = B0 * the matrix's column colour factors (the product it sums).
// One invocation per sample point, a workgroup holding counts.z whole patches of counts.y
// points each: on lavapipe (llvmpipe runs 8 invocations as one SIMD row and executes both sides
// of a branch whenever any lane takes it) the 8 points of one patch lie close together, so
// they mostly agree on the shadow lookups' early outs, where 8 neighbouring patches did not.
// The mean sums the points in the same order as a per-patch loop would.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = 64) in;

layout(set = 0, binding = 0) uniform Frame { FrameUniforms frame; };
layout(set = 0, binding = 1) uniform samplerCubeArrayShadow shadowCubes;
layout(set = 0, binding = 2) uniform sampler2DArrayShadow shadowMaps;
layout(set = 0, binding = 3, std430) readonly buffer Patches { GiPatch patches[]; };
layout(set = 0, binding = 4, std430) readonly buffer Samples { GiSample samples[]; };
layout(set = 0, binding = 5, std430) writeonly buffer Primary { vec4 b0[]; };
layout(set = 0, binding = 6, std430) readonly buffer ColumnColour { vec4 columnColour[]; };
layout(set = 0, binding = 7, std430) writeonly buffer Scaled { vec4 x[]; };  // padding stays 0
// Each sample point's own B0 (the first bounce's senders, bake::computeSenderSampleFormFactors).
layout(set = 0, binding = 8, std430) writeonly buffer PrimarySamples { vec4 b0s[]; };

// counts = (patches, points per patch s (1..64), patches per workgroup (64 / s),
//           1: write x | 2: write b0s)
layout(push_constant) uniform Push { GiPush push; };

#include "direct_light.glsl"

shared vec3 pointIrradiance[64];

void main() {
  uint s = push.counts.y, perGroup = push.counts.z;
  uint local = gl_LocalInvocationID.x;
  uint first = gl_WorkGroupID.x * perGroup;  // first patch of this workgroup
  uint point = first * s + local;            // sample point (patch-major)
  vec3 e = vec3(0);
  if (local < perGroup * s && point < push.counts.x * s) {
    GiSample p = samples[point];
    e = directIrradiance(p.position.xyz, p.normal.xyz);
    if ((push.counts.w & 2u) != 0u) {
      uint owner = point / s;
      b0s[point] = vec4(patches[owner].albedo.rgb * e + patches[owner].emission.rgb, 0.0);
    }
  }
  pointIrradiance[local] = e;
  barrier();
  uint i = first + local;
  if (local >= perGroup || i >= push.counts.x) return;
  vec3 sum = vec3(0);
  for (uint k = 0u; k < s; ++k) sum += pointIrradiance[local * s + k];
  sum /= float(s);
  vec3 b = patches[i].albedo.rgb * sum + patches[i].emission.rgb;
  b0[i] = vec4(b, 0.0);
  if ((push.counts.w & 1u) != 0u) x[i] = vec4(b * columnColour[i].rgb, 0.0);
}
