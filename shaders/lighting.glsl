// Direct Lambertian lighting from bounce's light types, shared by forward shading (and by
// any pass that shades surface points). Irradiance E is computed per light; outgoing
// radiance is albedo / pi * E.
#ifndef BOUNCE_LIGHTING_GLSL
#define BOUNCE_LIGHTING_GLSL

const float kPi = 3.14159265358979;

// Irradiance at x (normal n) from a uniformly emitting Lambertian quad of radiance 1,
// unoccluded: Lambert's polygon formula, E = 1/2 sum_i theta_i (n . unit(r_i x r_i+1))
// (Arvo 1995, "Applications of irradiance tensors"). Parts of the quad below x's horizon are
// not clipped, which underestimates E only for receivers that see the quad edge-on.
float quadIrradiance(vec3 x, vec3 n, vec3 c, vec3 u, vec3 v, vec3 lightNormal) {
  if (dot(lightNormal, x - c) <= 0.0) return 0.0;  // behind the one-sided emitter
  vec3 p[4] = vec3[4](c - u - v, c + u - v, c + u + v, c - u + v);
  float sum = 0.0;
  for (int i = 0; i < 4; ++i) {
    vec3 a = normalize(p[i] - x);
    vec3 b = normalize(p[(i + 1) & 3] - x);
    float cosTheta = clamp(dot(a, b), -1.0, 1.0);
    vec3 axb = cross(a, b);
    float len = length(axb);
    if (len > 1e-12) sum += acos(cosTheta) * dot(n, axb / len);
  }
  // The sum is positive when the corners' winding normal points away from x, i.e. when
  // cross(u, v) opposes the emitting normal (the receiver is in front of the emitter); a quad
  // wholly below x's horizon then comes out negative and is clamped to 0.
  float winding = dot(cross(u, v), lightNormal) < 0.0 ? 1.0 : -1.0;
  return max(0.0, 0.5 * sum * winding);
}

// glTF KHR_lights_punctual recommended range falloff.
float rangeFalloff(float d, float range) {
  if (range <= 0.0) return 1.0;
  float r = d / range;
  return clamp(1.0 - r * r * r * r, 0.0, 1.0);
}

#endif
