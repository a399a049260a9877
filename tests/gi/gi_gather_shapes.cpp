// The compressed gather's shader variants on lavapipe against the double-precision decode of
// the same blocks: x in a uniform buffer (at most 4096 patches) with 16- and 8-wide blocks
// (two invocations per block row and one), and x in a storage buffer past 4096 patches
// (gi_gather_wide.comp). The Cornell Box's multi-bounce matrices for K = 1 (no solve, so the
// large bake stays fast).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "engine/camera/scene_view.h"
#include "engine/bake/bake_scene.h"
#include "passes/renderer.h"
#include "tests/support/vulkan_test.h"

using namespace bounce;

namespace {

double l1(glm::dvec3 v) { return std::abs(v.x) + std::abs(v.y) + std::abs(v.z); }

// Largest per-patch relative difference |a - b|_1 / max(|b|_1, 1e-3 mean |b|_1); infinity for
// a non-finite a.
double worstRelative(const std::vector<glm::vec3>& a, const std::vector<glm::dvec3>& b) {
  double mean = 0;
  for (const glm::dvec3& v : b) mean += l1(v) / double(b.size());
  double worst = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    if (!std::isfinite(a[i].x) || !std::isfinite(a[i].y) || !std::isfinite(a[i].z)) return INFINITY;
    worst = std::max(worst, l1(glm::dvec3(a[i]) - b[i]) / std::max(l1(b[i]), 1e-3 * mean));
  }
  return worst;
}

class GiGatherShapes : public test::VulkanTest {
 protected:
  // Bakes the Cornell Box (K = 1), renders one frame, returns the worst relative difference of
  // H from the CPU decode of the same matrix times the GPU's B0; patches() is the bake's count.
  double worstDifference(uint32_t targetPatches, bake::Compression c, uint32_t rays) {
    const scene::Scene source = scene::loadScene(scene::builtinCornellBoxPath());
    bake::BakeParams p;
    p.patches.targetCount = targetPatches;
    p.patches.samplesPerPatch = 8;
    p.formFactors.raysPerPatch = rays;
    p.bounces = 1;
    p.compression = c;
    scene::Scene render;
    const bake::Bake b = bake::bakeScene(source, p, &render);
    patches_ = uint32_t(b.patches.size());
    passes::Renderer r(ctx(), render, {}, &b);
    passes::FrameParams f;
    f.camera = camera::initialCamera(render);
    f.lights = camera::initialLights(render);
    r.renderOffscreen(f, {16, 16}, false);
    const std::vector<glm::vec3> b0 = r.radiosity()->readPrimary(), h = r.radiosity()->readIrradiance();
    double sum = 0;
    for (const glm::vec3& v : h) sum += double(v.x + v.y + v.z);
    EXPECT_GT(sum, 0.0) << "no indirect light at all";
    return worstRelative(h, bake::multiply(b.matrix, b0));
  }
  uint32_t patches_ = 0;
};

TEST_F(GiGatherShapes, UniformXBlock16) {
  EXPECT_LT(worstDifference(400, bake::Compression::Block16, 256), 1e-4);
}

TEST_F(GiGatherShapes, UniformXBlock8) {
  EXPECT_LT(worstDifference(400, bake::Compression::Block8, 256), 1e-4);
}

TEST_F(GiGatherShapes, StorageXPast4096Patches) {
  const double worst = worstDifference(4400, bake::Compression::Block16, 16);
  ASSERT_GT(patches_, 4096u) << "the bake must exceed the uniform-buffer variant's 4096 patches";
  EXPECT_LT(worst, 1e-4);
}

}  // namespace
