#version 450
// Forward shading: direct Lambertian light per pixel with shadow maps and textured albedo,
// plus indirect irradiance from the GI passes times the pixel's own albedo (so texture
// detail survives; docs/design.md, "Shading"). Output: scene-linear HDR radiance.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(set = 0, binding = 0) uniform Frame { FrameUniforms frame; };
layout(set = 0, binding = 2) uniform sampler2D baseColorTexture;
layout(set = 0, binding = 3) uniform samplerCubeArrayShadow shadowCubes;
layout(set = 0, binding = 4) uniform sampler2DArrayShadow shadowMaps;

layout(push_constant) uniform Push { MaterialPush material; };

layout(location = 0) in vec3 vPosition;
layout(location = 1) in vec3 vNormal;
layout(location = 2) in vec2 vUv;
layout(location = 3) in vec3 vIndirect;

layout(location = 0) out vec4 outColor;

#include "direct_light.glsl"

void main() {
  vec4 albedo = material.baseColor;
  if ((material.flags.x & BOUNCE_MATERIAL_TEXTURED) != 0u) albedo *= texture(baseColorTexture, vUv);
  if ((material.flags.x & BOUNCE_MATERIAL_MASK) != 0u && albedo.a < material.emissive.w) discard;
  vec3 n = normalize(vNormal);
  if (!gl_FrontFacing) n = -n;
  // The triangle's own normal (derivatives within a primitive are of its plane), towards the eye.
  vec3 ng = cross(dFdx(vPosition), dFdy(vPosition));
  float len = length(ng);
  ng = len > 0.0 ? ng / len : n;
  if (dot(ng, frame.cameraPosition.xyz - vPosition) < 0.0) ng = -ng;
  vec3 irradiance = directIrradiance(vPosition, n, ng) + vIndirect;  // vIndirect is 0 when indirect is off
  vec3 radiance = albedo.rgb / kPi * irradiance + material.emissive.rgb;
  outColor = vec4(radiance, 1.0);
}
