#include "engine/camera/scene_view.h"

#include <algorithm>
#include <cstdio>

namespace bounce::camera {

CameraPose initialCamera(const scene::Scene& scene) {
  CameraPose pose;
  if (!scene.cameras.empty()) {
    const scene::Camera& c = scene.cameras.front();
    pose.position = c.position;
    pose.orientation = lookAlong(c.forward, c.up).value_or(glm::quat(1, 0, 0, 0));
    pose.yfov = c.yfov;
    return pose;
  }
  // From 80 % down the longest horizontal axis, a fifth of the way up, looking back along it.
  const glm::vec3 size = scene.bounds.size(), c = scene.bounds.centre();
  const bool alongX = size.x >= size.z;
  const glm::vec3 axis = alongX ? glm::vec3(1, 0, 0) : glm::vec3(0, 0, 1);
  const float half = 0.5f * (alongX ? size.x : size.z);
  pose.position = c + axis * (0.6f * half);
  pose.position.y = scene.bounds.min.y + 0.2f * size.y;
  glm::vec3 target = c - axis * (0.6f * half);
  target.y = scene.bounds.min.y + 0.3f * size.y;
  pose.orientation = lookAlong(target - pose.position, {0, 1, 0}).value_or(glm::quat(1, 0, 0, 0));
  pose.yfov = glm::radians(60.0f);
  return pose;
}

std::vector<scene::Light> initialLights(const scene::Scene& scene) {
  if (!scene.lights.empty()) return scene.lights;
  for (const scene::Material& m : scene.materials)
    if (m.emissive != glm::vec3(0)) return {};  // lit by its emitters (through GI)
  scene::Light sun;
  sun.type = scene::LightType::Directional;
  sun.name = "default sun";
  sun.direction = glm::normalize(glm::vec3(0.35f, -1.0f, 0.2f));
  sun.color = glm::vec3(1.0f, 0.95f, 0.88f);
  sun.intensity = 8.0f;
  std::fprintf(stderr, "%s: no lights in the scene; using a default directional sun\n",
               scene.source.string().c_str());
  return {sun};
}

std::vector<scene::Light> lightsAt(const std::vector<scene::Light>& base, const CameraPath* path, double t) {
  std::vector<scene::Light> lights = base;
  if (!path) return lights;
  for (uint32_t i = 0; i < lights.size(); ++i) {
    const auto pose = path->evaluateLight(i, t);
    if (!pose) continue;
    if (pose->position) lights[i].position = *pose->position;
    if (pose->direction) lights[i].direction = *pose->direction;
    if (pose->intensity) lights[i].intensity *= *pose->intensity;
  }
  return lights;
}

float nearPlane(const scene::Scene& scene) { return std::max(1e-4f * scene.bounds.diagonal(), 1e-6f); }

}  // namespace bounce::camera
