#pragma once
// The light sources as the path tracer samples them (private to engine/pathtrace): each
// scene::Light checked and reduced to what next-event estimation needs, with the glTF range
// falloff of shaders/direct_light.glsl. The sampling itself is Tracer::lightSamples
// (path_integrator.h), defined in light_sampling.cpp.
#include <glm/glm.hpp>

#include <algorithm>
#include <vector>

#include "engine/scene/scene.h"

namespace bounce::pathtrace {

struct LightInfo {
  scene::LightType type;
  glm::vec3 radiance;   // color * intensity
  glm::vec3 position;   // area: centre
  glm::vec3 direction;  // unit; area: emitting normal
  float range;
  float cosOuter, cosInner;
  glm::vec3 u, v;       // area half-edges
  float area;
};

inline float rangeFalloff(float d, float range) {
  if (range <= 0) return 1;
  const float r = d / range;
  return std::clamp(1.0f - r * r * r * r, 0.0f, 1.0f);
}

// The lights that emit (zero radiance and degenerate area lights left out). Throws
// bounce::Error naming the light for a non-finite value or a zero direction.
std::vector<LightInfo> prepareLights(const std::vector<scene::Light>& lights);

}  // namespace bounce::pathtrace
