// Direct Lambertian lighting from bounce's light types, shared by forward shading (and by
// any pass that shades surface points). Irradiance E is computed per light; outgoing
// radiance is albedo / pi * E.
#ifndef BOUNCE_LIGHTING_GLSL
#define BOUNCE_LIGHTING_GLSL

const float kPi = 3.14159265358979;

// Irradiance at x (normal n) from a uniformly emitting Lambertian quad of radiance 1,
// unoccluded: Lambert's polygon formula, E = 1/2 sum_i theta_i (n . unit(r_i x r_i+1))
// (Arvo 1995, "Applications of irradiance tensors"), over the part of the quad above x's
// horizon (the quad clipped by x's tangent plane): quadIrradiance below.

// Edge term of Lambert's formula for the edge a -> b: theta_ab (n . unit(a x b)).
float quadEdge(vec3 n, vec3 a, vec3 b) {
  a = normalize(a);
  b = normalize(b);
  float cosTheta = clamp(dot(a, b), -1.0, 1.0);
  vec3 axb = cross(a, b);
  float len = length(axb);
  return len > 1e-12 ? acos(cosTheta) * dot(n, axb / len) : 0.0;
}

// The clipping is done edge by edge without a corner array: each edge contributes its part
// above the horizon, and one closing edge runs along the horizon from where the quad leaves
// it to where it re-enters. The same edge terms as a clipped polygon, summed in another order;
// lavapipe compiles the variable-indexed corner array of the polygon version into slow code
// (injection at 1074 patches: 3.3 -> 1.8 ms).
float quadIrradiance(vec3 x, vec3 n, vec3 c, vec3 u, vec3 v, vec3 lightNormal) {
  if (dot(lightNormal, x - c) <= 0.0) return 0.0;  // behind the one-sided emitter
  vec3 p[4] = vec3[4](c - u - v - x, c + u - v - x, c + u + v - x, c - u + v - x);
  float sum = 0.0;
  vec3 exitP = vec3(0), entryP = vec3(0);
  bool clipped = false;
  for (int i = 0; i < 4; ++i) {
    vec3 a = p[i], b = p[(i + 1) & 3];
    float da = dot(n, a), db = dot(n, b);
    bool ina = da >= 0.0, inb = db >= 0.0;
    vec3 xp = a + (b - a) * (da / (da - db));  // used only when the edge crosses the horizon
    float t = quadEdge(n, ina ? a : xp, inb ? b : xp);
    sum += (ina || inb) ? t : 0.0;
    exitP = (ina && !inb) ? xp : exitP;
    entryP = (!ina && inb) ? xp : entryP;
    clipped = clipped || (ina != inb);
  }
  float closing = quadEdge(n, exitP, entryP);
  sum += clipped ? closing : 0.0;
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
