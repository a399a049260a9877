// Direct Lambertian lighting from bounce's light types, shared by forward shading (and by
// any pass that shades surface points). Irradiance E is computed per light; outgoing
// radiance is albedo / pi * E.
#ifndef BOUNCE_LIGHTING_GLSL
#define BOUNCE_LIGHTING_GLSL

const float kPi = 3.14159265358979;

// Irradiance at x (normal n) from a uniformly emitting Lambertian quad of radiance 1,
// unoccluded: Lambert's polygon formula, E = 1/2 sum_i theta_i (n . unit(r_i x r_i+1))
// (Arvo 1995, "Applications of irradiance tensors"), over the part of the quad above x's
// horizon (the quad clipped by x's tangent plane, Sutherland-Hodgman: at most 5 corners).
float quadIrradiance(vec3 x, vec3 n, vec3 c, vec3 u, vec3 v, vec3 lightNormal) {
  if (dot(lightNormal, x - c) <= 0.0) return 0.0;  // behind the one-sided emitter
  vec3 p[4] = vec3[4](c - u - v - x, c + u - v - x, c + u + v - x, c - u + v - x);
  vec3 q[5];
  int m = 0;
  for (int i = 0; i < 4; ++i) {
    vec3 a = p[i], b = p[(i + 1) & 3];
    float da = dot(n, a), db = dot(n, b);
    if (da >= 0.0) q[m++] = a;
    if ((da >= 0.0) != (db >= 0.0)) q[m++] = a + (b - a) * (da / (da - db));
  }
  if (m < 3) return 0.0;
  float sum = 0.0;
  for (int i = 0; i < m; ++i) {
    vec3 a = normalize(q[i]);
    vec3 b = normalize(q[i + 1 < m ? i + 1 : 0]);
    float cosTheta = clamp(dot(a, b), -1.0, 1.0);
    vec3 axb = cross(a, b);
    float len = length(axb);
    if (len > 1e-12) sum += acos(cosTheta) * dot(n, axb / len);
  }
  // The sum is positive when the corners' winding normal points away from x, i.e. when
  // cross(u, v) opposes the emitting normal (the receiver is in front of the emitter).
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
