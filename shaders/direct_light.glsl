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

// Visibility of the cube map `cube` (an index into the cube array) rendered from `centre`, at
// the normal-offset point q: one hardware 2x2 PCF tap.
float cubeTap(GpuLight L, float cube, vec3 centre, vec3 q) {
  vec3 v = q - centre;
  float axis = max(max(abs(v.x), abs(v.y)), abs(v.z));
  return texture(shadowCubes, vec4(v, cube), cubeDepth(axis, L.shadowParams.x, L.shadowParams.y));
}

// Point k of n on an area light's quad in [-1, 1]^2: passes::areaShadowSample (a Hammersley
// set at its strata's centres), n a power of two.
vec2 areaShadowSample(uint k, uint n) {
  if (n <= 1u) return vec2(0);
  uint r = bitfieldReverse(k) >> (32 - findMSB(n));
  return vec2((float(k) + 0.5) / float(n), (float(r) + 0.5) / float(n)) * 2.0 - 1.0;
}

float cubeShadow(GpuLight L, vec3 p, vec3 n) {
  vec3 offsetP = p + n * L.shadowParams.z;
  uint samples = uint(L.extentU.w);
  if (samples > 1u) {
    // An area light with a cube map per stratified point on its quad: the visibility of each
    // point weighted by the point's share of the irradiance, cos_receiver cos_light / r^2 (the
    // integrand of the unoccluded irradiance), so the shadow converges to the path tracer's
    // (the visible part of the light's solid angle) as the samples grow.
    // First four points spread over the quad (k = round(i (n - 1) / 3)): where they all see the
    // light, or none does, the point is taken as fully lit or in the umbra (4 taps instead of
    // n; misses only occluders that hide inner points and none of the four).
    float four = 0.0;
    for (uint i = 0u; i < 4u; ++i) {
      uint k = (i * (samples - 1u) + 1u) / 3u;
      vec2 st = areaShadowSample(k, samples);
      vec3 c = L.position.xyz + st.x * L.extentU.xyz + st.y * L.extentV.xyz;
      four += cubeTap(L, L.cone.z + float(k), c, offsetP);
    }
    if (four == 0.0 || four == 4.0) return four * 0.25;
    float sum = 0.0, weights = 0.0;
    for (uint k = 0u; k < samples; ++k) {
      vec2 st = areaShadowSample(k, samples);
      vec3 c = L.position.xyz + st.x * L.extentU.xyz + st.y * L.extentV.xyz;
      vec3 d = c - p;
      float d2 = max(dot(d, d), 1e-20);
      float w = max(dot(n, d), 0.0) * max(-dot(L.direction.xyz, d), 0.0) / (d2 * d2);
      sum += w * cubeTap(L, L.cone.z + float(k), c, offsetP);
      weights += w;
    }
    return weights > 0.0 ? sum / weights : 1.0;
  }
  // A point light (or an area light's centre only): 2x2 hardware PCF at four rotated-grid
  // offsets for softer edges.
  vec3 v = offsetP - L.position.xyz;
  float axis = max(max(abs(v.x), abs(v.y)), abs(v.z));
  float ref = cubeDepth(axis, L.shadowParams.x, L.shadowParams.y);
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

// n: the shading normal, ng: the geometric normal, both on the side the surface is seen
// from. As in the reference path tracer, light from below the geometric surface counts
// nothing even where the interpolated normal would still see it (the terminator of smooth
// shading on thin, folded surfaces such as Sponza's curtains, which the shadow maps cannot
// resolve at grazing incidence).
vec3 directIrradiance(vec3 p, vec3 n, vec3 ng) {
  vec3 e = vec3(0);
  for (uint i = 0u; i < frame.counts.x; ++i) {
    GpuLight L = frame.lights[i];
    uint type = uint(L.position.w);
    vec3 contribution = vec3(0);
    if (type == BOUNCE_LIGHT_DIRECTIONAL) {
      vec3 l = -L.direction.xyz;
      contribution = L.radiance.rgb * max(dot(n, l), 0.0) * step(0.0, dot(ng, l));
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
      contribution = L.radiance.rgb * falloff * max(dot(n, l), 0.0) * step(0.0, dot(ng, l));
    }
    if (any(greaterThan(contribution, vec3(0)))) e += contribution * shadowOf(L, p, n);
  }
  return e;
}

// Where the geometric normal is the shading normal (patch sample points).
vec3 directIrradiance(vec3 p, vec3 n) { return directIrradiance(p, n, n); }

#endif
