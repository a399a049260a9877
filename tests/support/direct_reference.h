#pragma once
// CPU references of direct light for tests: ray casting against the scene's triangles and
// Lambert's polygon irradiance from an area light (double precision, no acceleration: for
// the Cornell Box's few dozen triangles).
#include <algorithm>
#include <cmath>

#include <glm/glm.hpp>

#include "engine/scene/scene.h"
#include "passes/shadow_maps.h"

namespace bounce::test {

inline constexpr double kPi = 3.14159265358979323846;

// Möller-Trumbore over the non-emissive triangles (emitters cast no shadows in bounce);
// t in (tmin, tmax).
inline bool hitsAny(const scene::Scene& s, glm::dvec3 o, glm::dvec3 d, double tmin, double tmax) {
  for (const scene::Primitive& prim : s.primitives)
  for (size_t i = prim.firstIndex; i < prim.firstIndex + prim.indexCount; i += 3) {
    if (s.materials[prim.material].emissive != glm::vec3(0)) break;
    const glm::dvec3 a = s.vertices[s.indices[i]].position, b = s.vertices[s.indices[i + 1]].position,
                     c = s.vertices[s.indices[i + 2]].position;
    const glm::dvec3 e1 = b - a, e2 = c - a, p = glm::cross(d, e2);
    const double det = glm::dot(e1, p);
    if (std::abs(det) < 1e-12) continue;
    const glm::dvec3 tv = o - a;
    const double u = glm::dot(tv, p) / det;
    if (u < 0 || u > 1) continue;
    const glm::dvec3 q = glm::cross(tv, e1);
    const double v = glm::dot(d, q) / det;
    if (v < 0 || u + v > 1) continue;
    const double t = glm::dot(e2, q) / det;
    if (t > tmin && t < tmax) return true;
  }
  return false;
}

// Irradiance at x from a unit-radiance Lambertian quad (Lambert's formula) over the part of
// the quad above x's horizon (clipped by x's tangent plane), receiver in front of the light.
inline double quadIrradiance(glm::dvec3 x, glm::dvec3 n, const scene::Light& l) {
  const glm::dvec3 c = l.position, u = l.extentU, v = l.extentV;
  const glm::dvec3 p[4] = {c - u - v - x, c + u - v - x, c + u + v - x, c - u + v - x};
  glm::dvec3 q[5];
  int m = 0;
  for (int i = 0; i < 4; ++i) {
    const glm::dvec3 a = p[i], b = p[(i + 1) % 4];
    const double da = glm::dot(n, a), db = glm::dot(n, b);
    if (da >= 0) q[m++] = a;
    if ((da >= 0) != (db >= 0)) q[m++] = a + (b - a) * (da / (da - db));
  }
  if (m < 3) return 0.0;
  double sum = 0;
  for (int i = 0; i < m; ++i) {
    const glm::dvec3 a = glm::normalize(q[i]), b = glm::normalize(q[(i + 1) % m]);
    const glm::dvec3 axb = glm::cross(a, b);
    if (glm::length(axb) > 1e-15)
      sum += std::acos(std::clamp(glm::dot(a, b), -1.0, 1.0)) * glm::dot(n, glm::normalize(axb));
  }
  return std::max(0.0, 0.5 * std::abs(sum));
}

// Visibility of an area light as the engine's shadow maps estimate it, by ray casting: the
// light's `samples` stratified points (passes::areaShadowSample, one cube map each in the
// engine), each weighted by its share of the unoccluded irradiance, cos_receiver cos_light /
// r^2, as shaders/direct_light.glsl weights them. Rays leave x along n by `offset`.
inline double areaVisibility(const scene::Scene& s, glm::dvec3 x, glm::dvec3 n, const scene::Light& l,
                             uint32_t samples = passes::ShadowSettings{}.areaSamples, double offset = 1e-2) {
  double sum = 0, weights = 0;
  for (uint32_t k = 0; k < samples; ++k) {
    const glm::dvec2 st = passes::areaShadowSample(k, samples);
    const glm::dvec3 c = glm::dvec3(l.position) + st.x * glm::dvec3(l.extentU) + st.y * glm::dvec3(l.extentV);
    const glm::dvec3 d = c - x;
    const double d2 = std::max(glm::dot(d, d), 1e-20);
    const glm::dvec3 emitting = glm::normalize(glm::dvec3(l.direction));
    const double w = std::max(glm::dot(n, d), 0.0) * std::max(-glm::dot(emitting, d), 0.0) / (d2 * d2);
    if (!(w > 0)) continue;
    const double dist = std::sqrt(d2);
    weights += w;
    if (!hitsAny(s, x + n * offset, d / dist, 1e-3, dist - offset)) sum += w;
  }
  return weights > 0 ? sum / weights : 1.0;
}

}  // namespace bounce::test
