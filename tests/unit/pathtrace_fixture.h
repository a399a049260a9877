#pragma once
// What the path tracer's unit tests share (tests/unit/pathtrace_*.cpp): scenes built in code
// (the closed furnace box, quads), camera poses and render settings.
#include <glm/glm.hpp>

#include <cstdint>

#include "engine/camera/camera_pose.h"
#include "engine/pathtrace/path_tracer.h"
#include "engine/scene/scene.h"
#include "tests/support/quad_scene.h"

namespace bounce::pathtrace_test {

using pathtrace::PathTracer;
using pathtrace::PathTraceSettings;

constexpr double kPi = 3.14159265358979323846;

using Builder = test::QuadScene;

// The inside of the cube [-1,1]^3: six inward-facing quads of one material.
inline scene::Scene furnaceBox(float rho, float le) {
  Builder b;
  const uint32_t m = b.material(glm::vec3(rho), glm::vec3(le));
  for (int axis = 0; axis < 3; ++axis)
    for (float sign : {-1.0f, 1.0f}) {
      glm::vec3 c(0), u(0), v(0);
      c[axis] = sign;
      u[(axis + 1) % 3] = 1;
      v[(axis + 2) % 3] = 1;
      if (sign > 0) u = -u;  // front (cross(u, v)) towards the centre
      b.quad(c, u, v, m);
    }
  return b.s;
}

inline camera::CameraPose lookFrom(glm::vec3 position, glm::vec3 forward, glm::vec3 up, float yfovDegrees) {
  camera::CameraPose pose;
  pose.position = position;
  pose.orientation = *camera::lookAlong(forward, up);
  pose.yfov = glm::radians(yfovDegrees);
  return pose;
}

inline PathTraceSettings settings(uint32_t w, uint32_t h, uint32_t spp, uint32_t bounces, uint64_t seed = 1) {
  PathTraceSettings s;
  s.width = w;
  s.height = h;
  s.spp = spp;
  s.maxBounces = bounces;
  s.seed = seed;
  return s;
}

}  // namespace bounce::pathtrace_test
