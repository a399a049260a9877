// FlyCamera: keys move at the scene-scaled speed in the view frame, the mouse turns the
// expected way, pitch is clamped and roll never appears.
#include <gtest/gtest.h>

#include "engine/camera/fly_camera.h"

using namespace bounce::camera;

namespace {

CameraPose lookingAlong(glm::vec3 position, glm::vec3 forward) {
  return CameraPose{position, *lookAlong(forward, {0, 1, 0}), glm::radians(50.0f)};
}

}  // namespace

TEST(FlyCamera, StartsWhereThePoseIs) {
  const glm::vec3 dir = glm::normalize(glm::vec3(-1.0f, 0.4f, 0.3f));
  FlyCamera fly(lookingAlong({5, 6, 7}, dir), 100.0f);
  CameraPose p = fly.pose();
  EXPECT_EQ(p.position, glm::vec3(5, 6, 7));
  EXPECT_NEAR(glm::distance(p.forward(), dir), 0.0f, 1e-5f);
  EXPECT_FLOAT_EQ(p.yfov, glm::radians(50.0f));
  EXPECT_NEAR(fly.yaw(), std::atan2(1.0f, -0.3f), 1e-5f);
}

TEST(FlyCamera, KeysMoveAtSceneScaledSpeed) {
  const float sceneSize = 3000.0f;
  FlyCamera fly(lookingAlong({0, 0, 0}, {0, 0, -1}), sceneSize);
  const float speed = fly.settings().unitsPerSecond;
  EXPECT_NEAR(speed, 0.2f * sceneSize, 1e-3f);  // crosses the scene in about 5 s

  FlyInput w;
  w.forward = true;
  fly.update(0.5, w);
  EXPECT_NEAR(glm::distance(fly.pose().position, glm::vec3(0, 0, -0.5f * speed)), 0.0f, 1e-2f);

  FlyInput d;
  d.right = true;
  fly.update(1.0, d);
  EXPECT_NEAR(fly.pose().position.x, speed, 1e-2f);

  FlyInput e;
  e.up = true;
  e.fast = true;
  fly.update(0.25, e);
  EXPECT_NEAR(fly.pose().position.y, 0.25f * speed * fly.settings().fastFactor, 1e-2f);

  FlyInput q;
  q.down = true;
  glm::vec3 before = fly.pose().position;
  fly.update(0.0, q);
  EXPECT_EQ(fly.pose().position, before);  // no time, no motion
}

TEST(FlyCamera, OpposingKeysCancelAndDiagonalsAreNotFaster) {
  FlyCamera fly(lookingAlong({0, 0, 0}, {0, 0, -1}), 10.0f);
  FlyInput both;
  both.forward = both.back = true;
  fly.update(1.0, both);
  EXPECT_EQ(fly.pose().position, glm::vec3(0));

  FlyInput diagonal;
  diagonal.forward = diagonal.left = true;
  fly.update(1.0, diagonal);
  EXPECT_NEAR(glm::length(fly.pose().position), fly.settings().unitsPerSecond, 1e-4f);
  EXPECT_LT(fly.pose().position.x, 0.0f);
  EXPECT_LT(fly.pose().position.z, 0.0f);
}

TEST(FlyCamera, ForwardFollowsPitch) {
  FlyCamera fly(lookingAlong({0, 0, 0}, {0, 1, -1}), 10.0f);  // 45 degrees up
  FlyInput w;
  w.forward = true;
  fly.update(1.0, w);
  glm::vec3 p = fly.pose().position;
  EXPECT_NEAR(p.y, -p.z, 1e-4f);
  EXPECT_GT(p.y, 0.0f);
}

TEST(FlyCamera, MouseTurnsTheExpectedWay) {
  FlyCamera fly(lookingAlong({0, 0, 0}, {0, 0, -1}), 10.0f);
  FlyInput right;
  right.lookDx = 100.0;
  fly.update(0.016, right);
  EXPECT_GT(fly.pose().forward().x, 0.1f);  // mouse right: looking towards +X (right)
  EXPECT_NEAR(fly.yaw(), -100.0f * fly.settings().radiansPerPixel, 1e-6f);

  FlyInput down;
  down.lookDy = 50.0;
  fly.update(0.016, down);
  EXPECT_LT(fly.pose().forward().y, -0.1f);  // mouse down: looking down
}

TEST(FlyCamera, PitchIsClampedAndRollNeverAppears) {
  FlyCamera fly(lookingAlong({0, 0, 0}, {1, 0, 0}), 10.0f);
  FlyInput up;
  up.lookDy = -1e6;
  fly.update(0.016, up);
  EXPECT_FLOAT_EQ(fly.pitch(), fly.settings().maxPitch);
  CameraPose p = fly.pose();
  EXPECT_GT(p.up().y, 0.0f);  // not flipped over the top
  EXPECT_NEAR(p.right().y, 0.0f, 1e-6f);

  FlyInput down;
  down.lookDy = 1e6;
  down.lookDx = 12345.0;
  fly.update(0.016, down);
  EXPECT_FLOAT_EQ(fly.pitch(), -fly.settings().maxPitch);
  EXPECT_NEAR(fly.pose().right().y, 0.0f, 1e-6f);
  EXPECT_NEAR(glm::length(fly.pose().orientation), 1.0f, 1e-6f);

  // A rolled start pose comes out level.
  CameraPose rolled{{0, 0, 0}, *lookAlong({0, 0, -1}, {1, 1, 0}), 1.0f};
  EXPECT_NEAR(FlyCamera(rolled, 1.0f).pose().right().y, 0.0f, 1e-6f);
}
