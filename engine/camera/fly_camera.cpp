#include "engine/camera/fly_camera.h"

#include <algorithm>
#include <cmath>

namespace bounce::camera {

FlyCamera::FlyCamera(const CameraPose& start, float sceneSize)
    : position_(start.position), yfov_(start.yfov) {
  settings_.unitsPerSecond = 0.2f * sceneSize;
  // forward = (-sin(yaw) cos(pitch), sin(pitch), -cos(yaw) cos(pitch)); roll is dropped.
  const glm::vec3 f = start.forward();
  yaw_ = std::atan2(-f.x, -f.z);
  pitch_ = std::clamp(std::asin(std::clamp(f.y, -1.0f, 1.0f)), -settings_.maxPitch,
                      settings_.maxPitch);
}

glm::quat FlyCamera::orientation() const {
  return glm::angleAxis(yaw_, glm::vec3(0, 1, 0)) * glm::angleAxis(pitch_, glm::vec3(1, 0, 0));
}

void FlyCamera::update(double dt, const FlyInput& input) {
  // Mouse right turns right (negative yaw); mouse down looks down.
  yaw_ -= float(input.lookDx) * settings_.radiansPerPixel;
  yaw_ = std::remainder(yaw_, 2.0f * glm::pi<float>());
  pitch_ = std::clamp(pitch_ - float(input.lookDy) * settings_.radiansPerPixel,
                      -settings_.maxPitch, settings_.maxPitch);

  const glm::quat q = orientation();
  const glm::vec3 forward = q * glm::vec3(0, 0, -1), right = q * glm::vec3(1, 0, 0);
  glm::vec3 move = forward * float(input.forward - input.back) +
                   right * float(input.right - input.left) +
                   glm::vec3(0, 1, 0) * float(input.up - input.down);
  const float length = glm::length(move);
  if (length > 0.0f) {
    // Diagonals are no faster than straight moves.
    const float speed = settings_.unitsPerSecond * (input.fast ? settings_.fastFactor : 1.0f);
    position_ += move / std::max(length, 1.0f) * speed * float(dt);
  }
}

CameraPose FlyCamera::pose() const { return CameraPose{position_, orientation(), yfov_}; }

}  // namespace bounce::camera
