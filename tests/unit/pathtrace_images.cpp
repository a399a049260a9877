// The reference path tracer's images (engine/pathtrace): determinism over thread counts,
// continued renders and the two halves, full = direct + indirect, cancellation, bad input.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "engine/error.h"
#include "tests/unit/pathtrace_fixture.h"

using namespace bounce;
using namespace bounce::pathtrace_test;

namespace {

bool identical(const image::ImageRGBA32F& a, const image::ImageRGBA32F& b) {
  return a.width == b.width && a.height == b.height && a.pixels == b.pixels;
}

// The scene's first glTF camera as a pose.
camera::CameraPose sceneCamera(const scene::Scene& s) {
  camera::CameraPose cam;
  const scene::Camera& c = s.cameras.at(0);
  cam.position = c.position;
  cam.orientation = *camera::lookAlong(c.forward, c.up);
  cam.yfov = c.yfov;
  return cam;
}

TEST(PathTraceImages, DeterministicForASeedWhateverTheThreadCount) {
  const scene::Scene cornell = scene::loadScene(scene::builtinCornellBoxPath());
  ASSERT_EQ(cornell.lights.size(), 1u);
  const PathTracer pt(cornell);
  const camera::CameraPose cam = sceneCamera(cornell);
  PathTraceSettings s = settings(40, 40, 6, 32, 42);
  s.jobs = 1;
  const auto one = pt.render(cam, cornell.lights, s);
  s.jobs = 2;
  const auto two = pt.render(cam, cornell.lights, s);
  EXPECT_TRUE(identical(one.full, two.full));
  EXPECT_TRUE(identical(one.direct, two.direct));
  EXPECT_TRUE(identical(one.indirect, two.indirect));
  s.seed = 43;
  const auto other = pt.render(cam, cornell.lights, s);
  EXPECT_FALSE(identical(one.full, other.full)) << "the seed must matter";
  s.jitter = true;
  const auto jittered1 = pt.render(cam, cornell.lights, s);
  s.jobs = 1;
  const auto jittered2 = pt.render(cam, cornell.lights, s);
  EXPECT_TRUE(identical(jittered1.full, jittered2.full));

  // full = direct + indirect, exactly, and the split is meaningful (both parts lit).
  double sumDirect = 0, sumIndirect = 0;
  for (size_t i = 0; i < one.full.pixels.size(); ++i) {
    if (i % 4 == 3) {
      EXPECT_EQ(one.full.pixels[i], 1.0f);
      continue;
    }
    ASSERT_EQ(one.full.pixels[i], one.direct.pixels[i] + one.indirect.pixels[i]) << "value " << i;
    ASSERT_TRUE(std::isfinite(one.full.pixels[i]));
    sumDirect += one.direct.pixels[i];
    sumIndirect += one.indirect.pixels[i];
  }
  EXPECT_GT(sumIndirect, 0.1 * sumDirect);
  EXPECT_LT(sumIndirect, sumDirect);
  EXPECT_EQ(one.samples, 6u);
  EXPECT_FALSE(one.cancelled);
  EXPECT_GT(one.rays, one.paths);
}

TEST(PathTraceImages, ContinuedRenderAndHalvesAreTheSameSamples) {
  const scene::Scene cornell = scene::loadScene(scene::builtinCornellBoxPath());
  const PathTracer pt(cornell);
  const camera::CameraPose cam = sceneCamera(cornell);
  PathTraceSettings s = settings(24, 24, 6, 32, 9);
  const auto whole = pt.render(cam, cornell.lights, s);
  s.spp = 2;
  const auto first = pt.render(cam, cornell.lights, s);
  s.firstSample = 2;
  s.spp = 4;
  const auto rest = pt.render(cam, cornell.lights, s);
  EXPECT_EQ(whole.halfSamples[0], 3u);
  EXPECT_EQ(whole.halfSamples[1], 3u);
  EXPECT_EQ(rest.halfSamples[0], 2u);
  double worst = 0, worstHalf = 0, differ = 0;
  for (size_t i = 0; i < whole.full.pixels.size(); ++i) {
    if (i % 4 == 3) continue;
    const double combined = (2.0 * first.full.pixels[i] + 4.0 * rest.full.pixels[i]) / 6.0;
    worst = std::max(worst, std::abs(combined - whole.full.pixels[i]) / std::max(1e-3, double(whole.full.pixels[i])));
    const double halves = 0.5 * (whole.halves[0].pixels[i] + whole.halves[1].pixels[i]);
    worstHalf = std::max(worstHalf, std::abs(halves - whole.full.pixels[i]) / std::max(1e-3, double(whole.full.pixels[i])));
    differ += std::abs(whole.halves[0].pixels[i] - whole.halves[1].pixels[i]);
  }
  EXPECT_LT(worst, 1e-5) << "samples 0-1 and 2-5 weighted are the 6-sample render";
  EXPECT_LT(worstHalf, 1e-5) << "the even and odd halves average to the full image";
  EXPECT_GT(differ, 1.0) << "the halves are independent samples";
}

TEST(PathTraceImages, CancelKeepsTheCompletedPasses) {
  const scene::Scene box = furnaceBox(0.7f, 1.0f);
  const PathTracer pt(box);
  const auto cam = lookFrom({0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 90);
  // Cancelled between passes (from the progress callback, after pass 3).
  std::atomic<bool> cancel{false};
  int calls = 0;
  const auto partial = pt.render(cam, {}, settings(16, 16, 50, 64), [&](const pathtrace::PathTraceProgress& p) {
    ++calls;
    EXPECT_EQ(p.samplesTotal, 50u);
    EXPECT_EQ(p.samplesDone, uint32_t(calls));
    if (p.samplesDone == 3) cancel = true;
  }, &cancel);
  EXPECT_TRUE(partial.cancelled);
  EXPECT_EQ(partial.samples, 3u);
  EXPECT_EQ(calls, 3);
  const auto three = pt.render(cam, {}, settings(16, 16, 3, 64));
  EXPECT_TRUE(identical(partial.full, three.full)) << "the partial image is the first 3 passes";

  // Cancelled before it starts: no samples, black images of the right size.
  const auto none = pt.render(cam, {}, settings(8, 4, 10, 64), {}, &cancel);
  EXPECT_EQ(none.samples, 0u);
  EXPECT_TRUE(none.cancelled);
  ASSERT_EQ(none.full.pixelCount(), 32u);
  EXPECT_EQ(none.full.pixels[0], 0.0f);

  // Cancelled from another thread in the middle of a long render: it stops soon, drops the
  // pass in flight and keeps whole passes only.
  std::atomic<bool> stop{false};
  std::thread t([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
    stop = true;
  });
  const auto start = std::chrono::steady_clock::now();
  const auto cut = pt.render(cam, {}, settings(96, 96, 100000, 64), {}, &stop);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  t.join();
  EXPECT_TRUE(cut.cancelled);
  EXPECT_LT(seconds, 5.0);
  ASSERT_GT(cut.samples, 0u);
  EXPECT_TRUE(identical(cut.full, pt.render(cam, {}, settings(96, 96, cut.samples, 64)).full));
}

TEST(PathTraceImages, BadInputIsAnError) {
  const scene::Scene box = furnaceBox(0.5f, 1.0f);
  const PathTracer pt(box);
  const auto cam = lookFrom({0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 90);
  EXPECT_THROW(pt.render(cam, {}, settings(0, 8, 1, 1)), Error);
  EXPECT_THROW(pt.render(cam, {}, settings(8, 20000, 1, 1)), Error);
  EXPECT_THROW(pt.render(cam, {}, settings(8, 8, 0, 1)), Error);
  scene::Light bad;
  bad.type = scene::LightType::Spot;
  bad.direction = glm::vec3(0);
  EXPECT_THROW(pt.render(cam, {bad}, settings(8, 8, 1, 1)), Error);
  bad.type = scene::LightType::Point;
  bad.intensity = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(pt.render(cam, {bad}, settings(8, 8, 1, 1)), Error);
  camera::CameraPose wide = cam;
  wide.yfov = 3.5f;
  EXPECT_THROW(pt.render(wide, {}, settings(8, 8, 1, 1)), Error);
  scene::Scene broken = box;
  broken.indices[4] = 1000;
  EXPECT_THROW(PathTracer{broken}, Error);
}

}  // namespace
