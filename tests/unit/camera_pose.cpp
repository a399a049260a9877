// CameraPose view/projection: Vulkan clip conventions, depth ranges, the Cornell Box camera.
#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include "engine/camera/camera_pose.h"

using namespace bounce::camera;

namespace {

glm::vec3 toNdc(const glm::mat4& viewProj, glm::vec3 world) {
  glm::vec4 clip = viewProj * glm::vec4(world, 1.0f);
  return glm::vec3(clip) / clip.w;
}

CameraPose publishedCornellCamera() {
  CameraPose pose;
  pose.position = {278.0f, 273.0f, -800.0f};
  pose.orientation = *lookAlong({0, 0, 1}, {0, 1, 0});
  pose.yfov = glm::radians(39.3077f);
  return pose;
}

}  // namespace

TEST(CameraPose, CornellCameraSeesBackWallCentreAtImageCentre) {
  CameraPose cam = publishedCornellCamera();
  glm::mat4 vp = cam.projection(1.0f, 10.0f, 3000.0f) * cam.view();
  glm::vec3 centre = toNdc(vp, {278.0f, 273.0f, 0.0f});
  EXPECT_NEAR(centre.x, 0.0f, 1e-5f);
  EXPECT_NEAR(centre.y, 0.0f, 1e-5f);
  // In camera space that point is straight ahead, 800 mm down -Z.
  glm::vec4 eye = cam.view() * glm::vec4(278.0f, 273.0f, 0.0f, 1.0f);
  EXPECT_NEAR(eye.x, 0.0f, 1e-3f);
  EXPECT_NEAR(eye.y, 0.0f, 1e-3f);
  EXPECT_NEAR(eye.z, -800.0f, 1e-3f);
  // The ceiling is at the top of the image (NDC -y in Vulkan) and the red wall (x = 556)
  // on the left, as in the published image.
  EXPECT_LT(toNdc(vp, {278.0f, 548.8f, 0.0f}).y, -0.5f);
  EXPECT_LT(toNdc(vp, {556.0f, 273.0f, 0.0f}).x, -0.5f);
  // The front opening (z = 0, 548.8 mm tall) spans about the vertical field of view.
  EXPECT_NEAR(toNdc(vp, {278.0f, 273.0f + 0.5f * 548.8f, 0.0f}).y, -0.97f, 0.02f);
}

TEST(CameraPose, WorldUpMapsToNegativeNdcY) {
  CameraPose cam;  // at the origin looking down -Z, +Y up
  cam.yfov = glm::radians(60.0f);
  glm::mat4 vp = cam.projection(1.5f, 0.1f, 100.0f) * cam.view();
  const float tanHalf = std::tan(glm::radians(30.0f));
  glm::vec3 top = toNdc(vp, {0.0f, tanHalf * 5.0f, -5.0f});
  EXPECT_NEAR(top.y, -1.0f, 1e-5f);
  glm::vec3 right = toNdc(vp, {1.5f * tanHalf * 5.0f, 0.0f, -5.0f});
  EXPECT_NEAR(right.x, 1.0f, 1e-5f);
  EXPECT_NEAR(right.y, 0.0f, 1e-6f);
  EXPECT_GT(toNdc(vp, {0.0f, -1.0f, -5.0f}).y, 0.0f);
}

TEST(CameraPose, FiniteProjectionMapsNearToZeroAndFarToOne) {
  CameraPose cam;
  glm::mat4 p = cam.projection(1.0f, 0.5f, 200.0f);
  EXPECT_NEAR(toNdc(p, {0, 0, -0.5f}).z, 0.0f, 1e-6f);
  EXPECT_NEAR(toNdc(p, {0, 0, -200.0f}).z, 1.0f, 1e-6f);
  float mid = toNdc(p, {0, 0, -10.0f}).z;
  EXPECT_GT(mid, 0.0f);
  EXPECT_LT(mid, 1.0f);
  // Matches GLM's right-handed zero-to-one projection apart from the y flip.
  glm::mat4 reference = glm::perspectiveRH_ZO(cam.yfov, 1.0f, 0.5f, 200.0f);
  reference[1][1] = -reference[1][1];
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) EXPECT_NEAR(p[c][r], reference[c][r], 1e-6f) << c << r;
}

TEST(CameraPose, ReverseInfiniteProjectionMapsNearToOneAndInfinityToZero) {
  CameraPose cam;
  glm::mat4 p = cam.projection(16.0f / 9.0f, 0.25f, 0.0f);
  EXPECT_NEAR(toNdc(p, {0, 0, -0.25f}).z, 1.0f, 1e-6f);
  EXPECT_NEAR(toNdc(p, {0, 0, -1.0f}).z, 0.25f, 1e-6f);
  EXPECT_NEAR(toNdc(p, {0, 0, -1e9f}).z, 0.0f, 1e-8f);
  EXPECT_GT(toNdc(p, {0, 0, -1e9f}).z, 0.0f);  // still in front: not clipped
  EXPECT_GT(toNdc(p, {0, 0, -2.0f}).z, toNdc(p, {0, 0, -3.0f}).z);  // nearer is greater
}

TEST(CameraPose, ViewPutsCameraAtOriginLookingDownMinusZ) {
  CameraPose cam;
  cam.position = {1.0f, 2.0f, 3.0f};
  cam.orientation = *lookAlong({1.0f, -1.0f, 0.5f}, {0, 1, 0});
  glm::vec4 origin = cam.view() * glm::vec4(cam.position, 1.0f);
  EXPECT_NEAR(glm::length(glm::vec3(origin)), 0.0f, 1e-5f);
  glm::vec4 ahead = cam.view() * glm::vec4(cam.position + 4.0f * cam.forward(), 1.0f);
  EXPECT_NEAR(ahead.x, 0.0f, 1e-5f);
  EXPECT_NEAR(ahead.y, 0.0f, 1e-5f);
  EXPECT_NEAR(ahead.z, -4.0f, 1e-5f);
}

TEST(CameraPose, LookAlongBuildsOrthonormalFrame) {
  const glm::vec3 dir = glm::normalize(glm::vec3(1.0f, 0.3f, -2.0f));
  glm::quat q = *lookAlong(dir * 7.0f, {0, 2, 0});
  CameraPose cam{{}, q, 1.0f};
  EXPECT_NEAR(glm::length(q), 1.0f, 1e-6f);
  EXPECT_NEAR(glm::distance(cam.forward(), dir), 0.0f, 1e-6f);
  EXPECT_NEAR(cam.right().y, 0.0f, 1e-6f);  // no roll: right stays horizontal
  EXPECT_GT(cam.up().y, 0.0f);
  EXPECT_NEAR(glm::dot(cam.up(), cam.forward()), 0.0f, 1e-6f);
  // Looking straight up or along nothing has no defined roll.
  EXPECT_FALSE(lookAlong({0, 3, 0}, {0, 1, 0}).has_value());
  EXPECT_FALSE(lookAlong({0, 0, 0}, {0, 1, 0}).has_value());
  EXPECT_FALSE(lookAlong({0, 0, 1}, {0, 0, 0}).has_value());
}
