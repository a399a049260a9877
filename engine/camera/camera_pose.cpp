#include "engine/camera/camera_pose.h"

#include <cassert>
#include <cmath>

namespace bounce::camera {

glm::mat4 CameraPose::view() const {
  const glm::mat3 toWorld = glm::mat3_cast(orientation);
  const glm::mat3 toCamera = glm::transpose(toWorld);  // rotation inverse
  glm::mat4 v(toCamera);
  v[3] = glm::vec4(-(toCamera * position), 1.0f);
  return v;
}

glm::mat4 CameraPose::projection(float aspect, float znear, float zfar) const {
  assert(aspect > 0.0f && znear > 0.0f && (zfar == 0.0f || zfar > znear));
  const float f = 1.0f / std::tan(0.5f * yfov);
  glm::mat4 p(0.0f);  // p[column][row]
  p[0][0] = f / aspect;
  p[1][1] = -f;    // Vulkan's y axis points down the image
  p[2][3] = -1.0f;  // w_clip = -z_camera (distance in front of the camera)
  if (zfar == 0.0f) {
    p[2][2] = 0.0f;  // depth = znear / distance
    p[3][2] = znear;
  } else {
    p[2][2] = zfar / (znear - zfar);  // depth = far (d - near) / (d (far - near))
    p[3][2] = znear * zfar / (znear - zfar);
  }
  return p;
}

std::optional<glm::quat> lookAlong(glm::vec3 forward, glm::vec3 up) {
  const float forwardLength = glm::length(forward);
  if (!(forwardLength > 0.0f) || !std::isfinite(forwardLength)) return std::nullopt;
  const glm::vec3 f = forward / forwardLength;
  const glm::vec3 side = glm::cross(f, up);
  const float sideLength = glm::length(side);
  // Less than ~0.06 degrees between forward and up leaves the roll undefined.
  if (!(sideLength > 1e-3f * glm::length(up))) return std::nullopt;
  const glm::vec3 r = side / sideLength;
  const glm::vec3 u = glm::cross(r, f);
  return glm::normalize(glm::quat_cast(glm::mat3(r, u, -f)));  // columns: camera X, Y, Z
}

}  // namespace bounce::camera
