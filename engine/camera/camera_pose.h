#pragma once
// A camera pose and its Vulkan view/projection matrices.
//
// Conventions (glTF's): the camera looks down its local -Z, +Y is up, +X is right; the
// orientation rotates camera-local directions into world space. The world is right-handed.
// Clip space is Vulkan's: x right, y DOWN, depth 0..1.
#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>
#include <optional>

namespace bounce::camera {

struct CameraPose {
  glm::vec3 position{0.0f};
  glm::quat orientation{1.0f, 0.0f, 0.0f, 0.0f};  // camera -> world
  float yfov = glm::radians(45.0f);               // vertical field of view, radians

  glm::vec3 forward() const { return orientation * glm::vec3(0.0f, 0.0f, -1.0f); }
  glm::vec3 up() const { return orientation * glm::vec3(0.0f, 1.0f, 0.0f); }
  glm::vec3 right() const { return orientation * glm::vec3(1.0f, 0.0f, 0.0f); }

  // World -> camera (camera at the origin looking down -Z).
  glm::mat4 view() const;

  // Camera -> Vulkan clip space; world +Y up lands on NDC -Y (the top of the image).
  //  zfar > znear: conventional depth, znear -> 0, zfar -> 1.
  //  zfar == 0:    reverse-Z with an infinite far plane, znear -> 1, infinity -> 0. Use a
  //                GREATER depth test and clear depth to 0. Floats are densest near 0,
  //                which cancels the 1/distance falloff of depth: precision stays roughly
  //                constant relative to distance, and nothing is clipped far away.
  glm::mat4 projection(float aspect, float znear, float zfar) const;
};

// The orientation whose forward is `forward` and whose up is as close to `up` as possible;
// nullopt when forward has zero length or is parallel to up (no unique frame).
std::optional<glm::quat> lookAlong(glm::vec3 forward, glm::vec3 up);

}  // namespace bounce::camera
