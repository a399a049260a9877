// CameraPath interpolation: keyframes are hit, motion is continuous, rotations stay unit,
// the spline agrees with an independent centripetal Catmull-Rom, lights interpolate.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/camera/camera_path.h"
#include "engine/camera/spline.h"

using namespace bounce::camera;

namespace {

CameraKeyframe key(double t, glm::vec3 position, glm::vec3 target, float fovDeg) {
  return {t, CameraPose{position, *lookAlong(target - position, {0, 1, 0}), glm::radians(fovDeg)}};
}

// Uneven spacing in space and time, and turns of up to ~150 degrees between keys.
CameraPath wigglyPath() {
  return CameraPath({key(0.0, {0, 0, 0}, {0, 0, -10}, 40),
                     key(1.0, {3, 1, -2}, {10, 0, -5}, 50),
                     key(1.5, {3.5, 1, -6}, {-5, 3, -8}, 60),
                     key(4.0, {-4, 0.5, -7}, {0, 0, 10}, 45),
                     key(4.2, {-4.5, 0.2, -6}, {-20, 0, 0}, 30)});
}

float angleBetween(const glm::quat& a, const glm::quat& b) {
  return 2.0f * std::acos(std::min(1.0f, std::abs(glm::dot(a, b))));
}

// Centripetal Catmull-Rom by the Barry-Goldman pyramid, parameterised by knots: a
// formulation independent of the Hermite form the engine uses.
glm::dvec3 barryGoldman(glm::dvec3 p0, glm::dvec3 p1, glm::dvec3 p2, glm::dvec3 p3, double u) {
  double t0 = 0, t1 = t0 + std::sqrt(glm::length(p1 - p0));
  double t2 = t1 + std::sqrt(glm::length(p2 - p1)), t3 = t2 + std::sqrt(glm::length(p3 - p2));
  double t = t1 + u * (t2 - t1);
  auto lerp = [&](glm::dvec3 a, glm::dvec3 b, double ta, double tb) {
    return (tb - t) / (tb - ta) * a + (t - ta) / (tb - ta) * b;
  };
  glm::dvec3 a1 = lerp(p0, p1, t0, t1), a2 = lerp(p1, p2, t1, t2), a3 = lerp(p2, p3, t2, t3);
  glm::dvec3 b1 = lerp(a1, a2, t0, t2), b2 = lerp(a2, a3, t1, t3);
  return lerp(b1, b2, t1, t2);
}

}  // namespace

TEST(CameraPath, HitsKeyframesAtTheirTimes) {
  CameraPath path = wigglyPath();
  for (const CameraKeyframe& k : path.keyframes()) {
    CameraPose p = path.evaluate(k.time);
    EXPECT_NEAR(glm::distance(p.position, k.pose.position), 0.0f, 1e-5f) << k.time;
    EXPECT_NEAR(angleBetween(p.orientation, k.pose.orientation), 0.0f, 1e-3f) << k.time;
    EXPECT_NEAR(glm::distance(p.forward(), k.pose.forward()), 0.0f, 1e-5f) << k.time;
    EXPECT_FLOAT_EQ(p.yfov, k.pose.yfov) << k.time;
  }
}

TEST(CameraPath, IsContinuousAndStaysUnitLength) {
  CameraPath path = wigglyPath();
  const double h = 1e-4;
  CameraPose previous = path.evaluate(path.startTime());
  for (double t = path.startTime() + h; t <= path.endTime(); t += h) {
    CameraPose p = path.evaluate(t);
    EXPECT_NEAR(glm::length(p.orientation), 1.0f, 1e-5f) << t;
    // Bounded speed: < 200 units/s and < 200 rad/s over this path (it is much slower).
    ASSERT_LT(glm::distance(p.position, previous.position), 200.0 * h) << t;
    ASSERT_LT(angleBetween(p.orientation, previous.orientation), 200.0 * h) << t;
    ASSERT_LT(std::abs(p.yfov - previous.yfov), 10.0 * h) << t;
    previous = p;
  }
  // Both sides of each interior keyframe meet.
  for (size_t i = 1; i + 1 < path.keyframes().size(); ++i) {
    double t = path.keyframes()[i].time;
    CameraPose before = path.evaluate(t - 1e-7), after = path.evaluate(t + 1e-7);
    EXPECT_NEAR(glm::distance(before.position, after.position), 0.0f, 1e-4f);
    EXPECT_NEAR(angleBetween(before.orientation, after.orientation), 0.0f, 1e-3f);
  }
}

TEST(CameraPath, VelocityIsContinuousAcrossKeyframes) {
  // Linear and angular velocity just before and just after each interior key agree (C1 in
  // time), even though the keys are unevenly spaced in time and space; piecewise linear or
  // slerp interpolation, or a spline without the time warp, would jump here.
  CameraPath path = wigglyPath();
  const double h = 1e-4;
  auto angularVelocity = [](const glm::quat& from, const glm::quat& to, double dt) {
    glm::quat d = to * glm::inverse(from);
    if (d.w < 0) d = -d;
    return glm::vec3(d.x, d.y, d.z) * float(2.0 / dt);  // small-angle rotation vector
  };
  for (size_t i = 1; i + 1 < path.keyframes().size(); ++i) {
    const double t = path.keyframes()[i].time;
    CameraPose before = path.evaluate(t - h), at = path.evaluate(t), after = path.evaluate(t + h);
    glm::vec3 vBefore = (at.position - before.position) / float(h);
    glm::vec3 vAfter = (after.position - at.position) / float(h);
    EXPECT_LT(glm::distance(vBefore, vAfter), 0.01f * glm::length(vBefore) + 1e-2f)
        << "key " << i << " speed " << glm::length(vBefore) << " -> " << glm::length(vAfter);
    glm::vec3 wBefore = angularVelocity(before.orientation, at.orientation, h);
    glm::vec3 wAfter = angularVelocity(at.orientation, after.orientation, h);
    EXPECT_LT(glm::distance(wBefore, wAfter), 0.01f * glm::length(wBefore) + 1e-2f)
        << "key " << i << " angular speed " << glm::length(wBefore) << " -> "
        << glm::length(wAfter);
  }
}

TEST(CameraPath, HoldingStillComesToRest) {
  // Keys 1 and 2 share a position: the camera decelerates into key 1 and leaves key 2 from
  // rest instead of stopping dead.
  CameraPath path({key(0, {0, 0, 0}, {0, 0, -1}, 40), key(1, {0, 0, -4}, {0, 0, -5}, 40),
                   key(2, {0, 0, -4}, {-1, 0, -4}, 40), key(3, {0, 0, -8}, {0, 0, -9}, 40)});
  const double h = 1e-3;
  EXPECT_LT(glm::distance(path.evaluate(1.0 - h).position, path.evaluate(1.0).position), 1e-3f);
  EXPECT_LT(glm::distance(path.evaluate(2.0 + h).position, path.evaluate(2.0).position), 1e-3f);
  EXPECT_NEAR(glm::distance(path.evaluate(1.5).position, glm::vec3(0, 0, -4)), 0.0f, 1e-6f);
}

TEST(CameraPath, MatchesIndependentCentripetalCatmullRom) {
  std::vector<glm::dvec3> pts = {{0, 0, 0}, {1, 3, 0}, {1.2, 3.1, 0.5}, {6, -1, 2}, {7, 0, 0}};
  for (size_t s = 1; s + 2 < pts.size(); ++s)
    for (double u : {0.1, 0.37, 0.5, 0.9}) {
      glm::dvec3 engine = catmullRom(pts, {s, u});
      glm::dvec3 reference = barryGoldman(pts[s - 1], pts[s], pts[s + 1], pts[s + 2], u);
      EXPECT_NEAR(glm::distance(engine, reference), 0.0, 1e-9) << s << " " << u;
    }
}

TEST(CameraPath, EvenlySpacedCollinearKeysGiveUniformMotion) {
  CameraPath path({key(0, {0, 0, 0}, {0, 0, -1}, 40), key(1, {0, 0, -2}, {0, 0, -3}, 40),
                   key(2, {0, 0, -4}, {0, 0, -5}, 40), key(3, {0, 0, -6}, {0, 0, -7}, 40)});
  for (double t : {0.25, 0.5, 1.3, 2.9})
    EXPECT_NEAR(path.evaluate(t).position.z, -2.0 * t, 1e-5) << t;
}

TEST(CameraPath, RepeatedPositionsHoldStillWithoutNaN) {
  CameraPath path({key(0, {1, 1, 1}, {0, 0, -1}, 40), key(1, {1, 1, 1}, {5, 0, 0}, 40),
                   key(2, {4, 1, 1}, {5, 0, 0}, 40), key(3, {4, 1, 1}, {0, 0, 0}, 40)});
  EXPECT_NEAR(glm::distance(path.evaluate(0.5).position, glm::vec3(1, 1, 1)), 0.0f, 1e-6f);
  for (double t = 0.0; t <= 3.0; t += 0.01) {
    CameraPose p = path.evaluate(t);
    ASSERT_TRUE(std::isfinite(p.position.x + p.position.y + p.position.z)) << t;
    ASSERT_NEAR(glm::length(p.orientation), 1.0f, 1e-5f) << t;
  }
}

TEST(CameraPath, TwoKeysTurnAtConstantRateTheShortWay) {
  // Forward -Z to forward -X: a 90 degree yaw; halfway is 45 degrees.
  CameraPath path({key(0, {0, 0, 0}, {0, 0, -1}, 40), key(2, {0, 0, 0}, {-1, 0, 0}, 40)});
  glm::vec3 mid = path.evaluate(1.0).forward();
  EXPECT_NEAR(glm::distance(mid, glm::normalize(glm::vec3(-1, 0, -1))), 0.0f, 1e-5f);
  glm::vec3 quarter = path.evaluate(0.5).forward();
  EXPECT_NEAR(std::atan2(-quarter.x, -quarter.z), glm::radians(22.5f), 1e-5f);
}

TEST(CameraPath, ClampsOutsideItsTimeRange) {
  CameraPath path = wigglyPath();
  const CameraPose& first = path.keyframes().front().pose;
  const CameraPose& last = path.keyframes().back().pose;
  EXPECT_NEAR(glm::distance(path.evaluate(-100.0).position, first.position), 0.0f, 1e-6f);
  EXPECT_NEAR(glm::distance(path.evaluate(1e9).position, last.position), 0.0f, 1e-5f);
  EXPECT_NEAR(glm::distance(path.evaluate(NAN).position, first.position), 0.0f, 1e-6f);
}

TEST(CameraPath, FramesSpreadEvenlyOverTheDuration) {
  CameraPath path = wigglyPath();
  EXPECT_DOUBLE_EQ(path.timeAtFrame(0, 43), path.startTime());
  EXPECT_DOUBLE_EQ(path.timeAtFrame(42, 43), path.endTime());
  EXPECT_DOUBLE_EQ(path.timeAtFrame(21, 43), 0.5 * (path.startTime() + path.endTime()));
  EXPECT_DOUBLE_EQ(path.timeAtFrame(0, 1), path.startTime());
  EXPECT_NEAR(glm::distance(path.evaluateAtFrame(42, 43).position,
                            path.keyframes().back().pose.position), 0.0f, 1e-5f);
}

TEST(CameraPath, SingleKeyframeIsAConstantPose) {
  CameraPath path({key(3.0, {1, 2, 3}, {1, 2, 0}, 35)});
  EXPECT_DOUBLE_EQ(path.duration(), 0.0);
  for (double t : {-1.0, 3.0, 10.0}) {
    CameraPose p = path.evaluate(t);
    EXPECT_EQ(p.position, glm::vec3(1, 2, 3));
    EXPECT_FLOAT_EQ(p.yfov, glm::radians(35.0f));
  }
  EXPECT_EQ(path.evaluateAtFrame(5, 10).position, glm::vec3(1, 2, 3));
}

TEST(CameraPath, LightTracksInterpolateTheirOwnFields) {
  std::map<uint32_t, std::vector<LightKeyframe>> lights;
  lights[2] = {{0.0, {glm::vec3(0, 5, 0), std::nullopt, 1.0f}},
               {2.0, {glm::vec3(4, 5, 0), std::nullopt, 0.0f}}};
  lights[7] = {{0.0, {std::nullopt, glm::vec3(0, -1, 0), std::nullopt}},
               {1.0, {std::nullopt, glm::vec3(3, 0, 0), std::nullopt}}};  // normalised
  CameraPath path({key(0, {0, 0, 0}, {0, 0, -1}, 40)}, lights);

  EXPECT_FALSE(path.evaluateLight(0, 1.0).has_value());
  EXPECT_EQ(path.lightIndices(), (std::vector<uint32_t>{2, 7}));

  LightPose point = *path.evaluateLight(2, 1.0);
  ASSERT_TRUE(point.position && point.intensity);
  EXPECT_FALSE(point.direction.has_value());
  EXPECT_NEAR(glm::distance(*point.position, glm::vec3(2, 5, 0)), 0.0f, 1e-5f);
  EXPECT_FLOAT_EQ(*point.intensity, 0.5f);
  EXPECT_NEAR(glm::distance(*path.evaluateLight(2, 2.0)->position, glm::vec3(4, 5, 0)), 0.0f,
              1e-6f);

  LightPose sun = *path.evaluateLight(7, 0.5);
  ASSERT_TRUE(sun.direction.has_value());
  EXPECT_NEAR(glm::length(*sun.direction), 1.0f, 1e-6f);
  EXPECT_NEAR(glm::distance(*sun.direction, glm::normalize(glm::vec3(1, -1, 0))), 0.0f, 1e-5f);
  EXPECT_NEAR(glm::distance(*path.evaluateLight(7, 5.0)->direction, glm::vec3(1, 0, 0)), 0.0f,
              1e-6f);
}

TEST(CameraPath, OppositeLightDirectionsStillInterpolate) {
  glm::dvec3 d = slerpDirection({0, 1, 0}, {0, -1, 0}, 0.5);
  EXPECT_NEAR(glm::length(d), 1.0, 1e-9);
  EXPECT_NEAR(d.y, 0.0, 1e-9);
  EXPECT_NEAR(glm::distance(slerpDirection({0, 1, 0}, {0, -1, 0}, 1.0), glm::dvec3(0, -1, 0)),
              0.0, 1e-9);
}
