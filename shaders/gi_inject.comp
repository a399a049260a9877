#version 450
// Light injection: primary radiosity per patch, B0 = albedo * mean direct irradiance over the
// patch's sample points (same lights and shadow maps as forward shading) + emission.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = 64) in;

layout(set = 0, binding = 0) uniform Frame { FrameUniforms frame; };
layout(set = 0, binding = 1) uniform samplerCubeArrayShadow shadowCubes;
layout(set = 0, binding = 2) uniform sampler2DArrayShadow shadowMaps;
layout(set = 0, binding = 3, std430) readonly buffer Patches { GiPatch patches[]; };
layout(set = 0, binding = 4, std430) readonly buffer Samples { GiSample samples[]; };
layout(set = 0, binding = 5, std430) writeonly buffer Primary { vec4 b0[]; };

layout(push_constant) uniform Push { GiPush push; };

#include "direct_light.glsl"

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= push.counts.x) return;
  uint s = push.counts.y;
  vec3 e = vec3(0);
  for (uint k = 0u; k < s; ++k) {
    GiSample p = samples[i * s + k];
    e += directIrradiance(p.position.xyz, p.normal.xyz);
  }
  e /= float(s);
  b0[i] = vec4(patches[i].albedo.rgb * e + patches[i].emission.rgb, 0.0);
}
