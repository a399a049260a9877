// Direct light at a surface point from the frame's lights, with shadow-map visibility:
// shared by forward shading (per pixel) and light injection (per patch sample point), so the
// radiosity sees exactly the light the pixels see. The includer declares `frame`
// (FrameUniforms), `shadowCubes` (samplerCubeArrayShadow) and `shadowMaps`
// (sampler2DArrayShadow). Outside fragment shaders glslang samples level 0 explicitly.
#ifndef BOUNCE_DIRECT_LIGHT_GLSL
#define BOUNCE_DIRECT_LIGHT_GLSL
#include "lighting.glsl"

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

#endif
