#version 450
// Forward shading: direct Lambertian light per pixel with shadow maps and textured albedo,
// plus indirect irradiance from the GI passes times the pixel's own albedo (so texture
// detail survives; see ../shared/design/methods.md). Output: scene-linear HDR radiance.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "lighting.glsl"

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

// Depth a cube face's 90-degree perspective (glm perspectiveRH_ZO) stores at distance d
// along the face's axis.
float cubeDepth(float d, float n, float f) { return (f / (f - n)) * (1.0 - n / d); }

float cubeShadow(GpuLight L, vec3 p, vec3 n) {
  vec3 offsetP = p + n * L.shadowParams.z;
  vec3 v = offsetP - L.position.xyz;
  float axis = max(max(abs(v.x), abs(v.y)), abs(v.z));
  float ref = cubeDepth(axis, L.shadowParams.x, L.shadowParams.y);
  // 2x2 hardware PCF plus a small rotated-grid kernel for softer edges.
  vec3 t1 = normalize(cross(abs(v.y) < 0.99 * length(v) ? vec3(0, 1, 0) : vec3(1, 0, 0), v));
  vec3 t2 = cross(normalize(v), t1);
  float r = L.shadowParams.w * axis * 1.5;
  float s = 0.0;
  const vec2 k[4] = vec2[4](vec2(-0.4, -1.0), vec2(1.0, -0.4), vec2(0.4, 1.0), vec2(-1.0, 0.4));
  for (int i = 0; i < 4; ++i) {
    vec3 dir = v + r * (k[i].x * t1 + k[i].y * t2);
    s += texture(shadowCubes, vec4(dir, L.cone.z), ref);
  }
  return s * 0.25;
}

float mapShadow(GpuLight L, vec3 p, vec3 n) {
  vec4 c = L.shadowMatrix * vec4(p + n * L.shadowParams.z, 1.0);
  vec3 q = c.xyz / c.w;
  vec2 uv = q.xy * 0.5 + 0.5;
  if (any(lessThan(uv, vec2(0))) || any(greaterThan(uv, vec2(1))) || q.z > 1.0) return 1.0;
  float t = L.shadowParams.w;
  float s = 0.0;
  for (int y = -1; y <= 1; ++y)
    for (int x = -1; x <= 1; ++x) s += texture(shadowMaps, vec4(uv + vec2(x, y) * t, L.cone.z, q.z));
  return s / 9.0;
}

float shadowOf(GpuLight L, vec3 p, vec3 n) {
  uint kind = uint(L.cone.w);
  if (kind == BOUNCE_SHADOW_CUBE) return cubeShadow(L, p, n);
  if (kind == BOUNCE_SHADOW_2D) return mapShadow(L, p, n);
  return 1.0;
}

vec3 directIrradiance(vec3 p, vec3 n) {
  vec3 e = vec3(0);
  for (uint i = 0u; i < frame.counts.x; ++i) {
    GpuLight L = frame.lights[i];
    uint type = uint(L.position.w);
    vec3 contribution = vec3(0);
    if (type == BOUNCE_LIGHT_DIRECTIONAL) {
      contribution = L.radiance.rgb * max(dot(n, -L.direction.xyz), 0.0);
    } else if (type == BOUNCE_LIGHT_AREA) {
      contribution = L.radiance.rgb *
                     quadIrradiance(p, n, L.position.xyz, L.extentU.xyz, L.extentV.xyz, L.direction.xyz);
    } else {
      vec3 toLight = L.position.xyz - p;
      float d2 = max(dot(toLight, toLight), 1e-12);
      float d = sqrt(d2);
      vec3 l = toLight / d;
      float falloff = rangeFalloff(d, L.direction.w) / d2;
      if (type == BOUNCE_LIGHT_SPOT) {
        float cd = dot(-l, L.direction.xyz);
        float t = clamp((cd - L.cone.x) / max(L.cone.y - L.cone.x, 1e-4), 0.0, 1.0);
        falloff *= t * t;
      }
      contribution = L.radiance.rgb * falloff * max(dot(n, l), 0.0);
    }
    if (any(greaterThan(contribution, vec3(0)))) e += contribution * shadowOf(L, p, n);
  }
  return e;
}

void main() {
  vec4 albedo = material.baseColor;
  if ((material.flags.x & BOUNCE_MATERIAL_TEXTURED) != 0u) albedo *= texture(baseColorTexture, vUv);
  if ((material.flags.x & BOUNCE_MATERIAL_MASK) != 0u && albedo.a < material.emissive.w) discard;
  vec3 n = normalize(vNormal);
  if (!gl_FrontFacing) n = -n;
  vec3 irradiance = directIrradiance(vPosition, n) + vIndirect;  // vIndirect is 0 when indirect is off
  vec3 radiance = albedo.rgb / kPi * irradiance + material.emissive.rgb;
  outColor = vec4(radiance, 1.0);
}
