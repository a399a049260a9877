// The reference path tracer against the engine on the built-in Cornell Box, direct light only:
// the same camera, lights and materials must give the same image up to the engine's
// shadow-map approximations (hard shadows from the light's centre, PCF) and the tracer's noise.
// Then the full reference image: indirect light adds colour bleeding from the walls.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/camera/scene_view.h"
#include "engine/pathtrace/path_tracer.h"
#include "engine/scene/scene.h"
#include "passes/renderer.h"
#include "tests/support/vulkan_test.h"

using namespace bounce;

namespace {

constexpr uint32_t kSize = 128;

class ReferenceCornell : public test::VulkanTest {
 protected:
  void SetUp() override {
    VulkanTest::SetUp();
    scene_ = scene::loadScene(scene::builtinCornellBoxPath());
  }
  scene::Scene scene_;
};

glm::dvec3 meanOf(const image::ImageRGBA32F& img, uint32_t x0, uint32_t y0, uint32_t x1, uint32_t y1) {
  glm::dvec3 s(0);
  for (uint32_t y = y0; y < y1; ++y)
    for (uint32_t x = x0; x < x1; ++x) s += glm::dvec3(img.at(x, y)[0], img.at(x, y)[1], img.at(x, y)[2]);
  return s / double((x1 - x0) * (y1 - y0));
}

TEST_F(ReferenceCornell, DirectLightAgreesWithTheEngine) {
  const camera::CameraPose cam = camera::initialCamera(scene_);
  const std::vector<scene::Light> lights = camera::initialLights(scene_);

  passes::Renderer renderer(ctx(), scene_);
  passes::FrameParams params;
  params.camera = cam;
  params.lights = lights;
  params.indirect = false;
  const image::ImageRGBA32F engine = renderer.renderOffscreen(params, {kSize, kSize}, true).hdr;

  pathtrace::PathTraceSettings s;
  s.width = s.height = kSize;
  s.spp = 64;
  s.maxBounces = 0;
  const pathtrace::PathTracer tracer(scene_);
  const pathtrace::PathTraceResult ref = tracer.render(cam, lights, s);
  ASSERT_EQ(ref.samples, 64u);

  // Whole-image mean radiance per channel.
  const glm::dvec3 me = meanOf(engine, 0, 0, kSize, kSize), mr = meanOf(ref.direct, 0, 0, kSize, kSize);
  std::printf("mean radiance: engine (%.4f %.4f %.4f), reference (%.4f %.4f %.4f)\n", me.r, me.g, me.b, mr.r, mr.g,
              mr.b);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(mr[c] / me[c], 1.0, 0.03) << "channel " << c;

  // Blocks of 16x16 pixels. Soft (reference) and hard (engine) shadows move some light between
  // neighbouring blocks along the shadow edges, and the engine's polygon irradiance
  // (shaders/lighting.glsl) does not clip the light at the receiver's horizon, which darkens
  // faces whose plane cuts through the light - the blocks' vertical faces; the tall block's
  // front gets about 40 % too little there (checked by numerical integration). So: every block
  // within 15 % of the image mean luminance (+ 5 % of its own), most within 5 % of their own
  // or 1 % of the mean.
  const double meanLum = me.r + me.g + me.b;
  int blocks = 0, close = 0;
  double worst = 0;
  for (uint32_t by = 0; by < kSize; by += 16)
    for (uint32_t bx = 0; bx < kSize; bx += 16) {
      const glm::dvec3 e = meanOf(engine, bx, by, bx + 16, by + 16), r = meanOf(ref.direct, bx, by, bx + 16, by + 16);
      const double le = e.r + e.g + e.b, lr = r.r + r.g + r.b, diff = std::abs(lr - le);
      worst = std::max(worst, diff / meanLum);
      EXPECT_LT(diff, 0.15 * meanLum + 0.05 * le) << "block at " << bx << "," << by << ": engine " << le
                                                   << ", reference " << lr;
      ++blocks;
      close += diff < std::max(0.05 * le, 0.01 * meanLum);
    }
  std::printf("%d of %d blocks within 5 %% (or 1 %% of the mean); worst difference %.3f of the mean\n", close, blocks,
              worst);
  EXPECT_GE(close, blocks * 3 / 4);

  // Red wall left, green wall right, light at the top centre - in both images.
  for (const image::ImageRGBA32F* img : {&engine, &ref.direct}) {
    const glm::dvec3 left = meanOf(*img, 2, 56, 10, 72), right = meanOf(*img, kSize - 10, 56, kSize - 2, 72);
    EXPECT_GT(left.r, 4 * left.g) << (img == &engine ? "engine" : "reference") << ": red wall on the left";
    EXPECT_GT(right.g, 2 * right.r) << (img == &engine ? "engine" : "reference") << ": green wall on the right";
  }
  const float* light = ref.direct.at(kSize / 2, uint32_t(0.14 * kSize));
  EXPECT_GT(light[0], 10.0f) << "the light's emission near the top centre";
  EXPECT_NEAR(light[0], engine.at(kSize / 2, uint32_t(0.14 * kSize))[0], 1e-3f * light[0]);
}

TEST_F(ReferenceCornell, IndirectLightBleedsTheWallColours) {
  const camera::CameraPose cam = camera::initialCamera(scene_);
  pathtrace::PathTraceSettings s;
  s.width = s.height = 64;
  s.spp = 32;
  const pathtrace::PathTracer tracer(scene_);
  const pathtrace::PathTraceResult r = tracer.render(cam, camera::initialLights(scene_), s);
  // The white floor near the red wall is reddish in indirect light, near the green wall greenish.
  const glm::dvec3 nearRed = meanOf(r.indirect, 8, 56, 20, 62), nearGreen = meanOf(r.indirect, 44, 56, 56, 62);
  EXPECT_GT(nearRed.r / nearRed.g, 1.15 * nearGreen.r / nearGreen.g);
  const glm::dvec3 all = meanOf(r.indirect, 0, 0, 64, 64), direct = meanOf(r.direct, 0, 0, 64, 64);
  // Indirect light is a good fraction of the direct (about a quarter of the image mean here).
  EXPECT_GT(all.g, 0.2 * direct.g);
  EXPECT_LT(all.g, direct.g);
  std::printf("indirect / direct mean (green): %.3f; near red wall r/g %.3f, near green wall r/g %.3f\n",
              all.g / direct.g, nearRed.r / nearRed.g, nearGreen.r / nearGreen.g);
}

}  // namespace
