// Hard cases of the whole GI pipeline (bake + GPU passes): a closed furnace box against its
// analytic radiosity for albedo up to 0.999, infinite and K bounces; zero albedo; patches
// from micrometres to kilometres; and the Cornell Box scaled by 1e-3 and 1e3 rendering the
// same image. No NaN or Inf anywhere.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/camera/scene_view.h"
#include "engine/bake/bake_scene.h"
#include "passes/renderer.h"
#include "tests/support/furnace_box.h"
#include "tests/support/vulkan_test.h"

using namespace bounce;

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Result {
  std::vector<glm::vec3> b0, h;
  bake::Bake bake;
};

Result runGi(vk::Context& ctx, const scene::Scene& source, int bounces, bake::Compression c, uint32_t patches = 150) {
  bake::BakeParams params;
  params.patches.targetCount = patches;
  params.formFactors.raysPerPatch = 256;
  params.bounces = bounces;
  params.compression = c;
  Result r;
  scene::Scene render;
  r.bake = bake::bakeScene(source, params, &render);
  passes::Renderer renderer(ctx, render, {}, &r.bake);
  passes::FrameParams frame;
  frame.camera = camera::initialCamera(render);
  frame.lights = camera::initialLights(render);
  EXPECT_TRUE(frame.lights.empty());  // lit by its emission alone
  renderer.renderOffscreen(frame, {32, 32}, false);
  r.b0 = renderer.radiosity()->readPrimary();
  r.h = renderer.radiosity()->readIrradiance();
  return r;
}

bool finite(const std::vector<glm::vec3>& v) {
  for (const glm::vec3& x : v)
    if (!(std::isfinite(x.x) && std::isfinite(x.y) && std::isfinite(x.z))) return false;
  return true;
}

class GiStability : public test::VulkanTest {};

// B = B0 + rho H must equal e / (1 - rho) (infinite bounces) and e (1 - rho^(K+1)) / (1 - rho)
// (K bounces) on every patch: in a closed box every row of F sums to 1, so this holds
// whatever the Monte Carlo noise of the individual form factors.
TEST_F(GiStability, FurnaceBoxMatchesAnalyticRadiosity) {
  const float e = 1.0f;
  for (float rho : {0.5f, 0.9f, 0.99f, 0.999f}) {
    const scene::Scene box = test::furnaceBox(1.0f, rho, e);
    for (int K : {bake::kInfiniteBounces, 1, 3, 8}) {
      const Result r = runGi(ctx(), box, K, bake::Compression::None);
      ASSERT_TRUE(finite(r.h));
      const double expected = K < 0 ? e / (1.0 - rho) : e * (1.0 - std::pow(double(rho), K + 1)) / (1.0 - rho);
      double worst = 0;
      for (size_t i = 0; i < r.h.size(); ++i) {
        const double albedo = r.bake.patches.patches[i].albedo.x;
        ASSERT_NEAR(albedo, rho, 1e-6);
        for (int c = 0; c < 3; ++c)
          worst = std::max(worst, std::abs((r.b0[i][c] + albedo * r.h[i][c]) / expected - 1.0));
      }
      EXPECT_LT(worst, 1e-3) << "rho " << rho << ", bounces " << bake::bouncesName(K);
    }
  }
}

// The vertex gather in the furnace: every vertex sees the closed box (its row sums to 1) and
// the box's radiosity is uniform, so the per-vertex irradiance is B = e / (1 - rho) exactly,
// at every scale - also for the vertices on the box's edges and corners, whose rays graze the
// neighbouring faces.
TEST_F(GiStability, FurnaceVertexGatherIsTheUniformRadiosity) {
  for (float size : {1e-3f, 1.0f, 1e3f}) {
    const float rho = 0.9f, e = 1.0f;
    bake::BakeParams params;
    params.patches.targetCount = 150;
    params.formFactors.raysPerPatch = 256;
    params.vertexGather.rays = 64;
    params.compression = bake::Compression::Block16;
    scene::Scene render;
    const bake::Bake b = bake::bakeScene(test::furnaceBox(size, rho, e), params, &render);
    ASSERT_EQ(b.vertexGather.rows, render.vertices.size());
    for (uint32_t v = 0; v < b.vertexGather.rows; ++v) ASSERT_NEAR(b.vertexGather.rowSum(v), 1.0, 1e-6) << v;
    passes::Renderer renderer(ctx(), render, {}, &b);
    passes::FrameParams frame;
    frame.camera = camera::initialCamera(render);
    renderer.renderOffscreen(frame, {32, 32}, false);
    bool vertexGather = false, spread = false;
    for (const std::string& n : renderer.plan().passNames()) {
      vertexGather |= n == "gi vertex gather";
      spread |= n == "gi spread";
    }
    EXPECT_TRUE(vertexGather);
    EXPECT_FALSE(spread) << "the vertex gather replaces the spread";
    std::vector<glm::vec4> out(render.vertices.size());
    renderer.indirectIrradiance().download(out.data(), out.size() * sizeof(glm::vec4));
    // B = e / (1 - rho) up to the compressed matrix's error (rows of H within ~1 %).
    double worst = 0;
    for (const glm::vec4& x : out) worst = std::max(worst, std::abs(double(x.x) * (1 - rho) / e - 1.0));
    EXPECT_LT(worst, 0.01) << "size " << size;
  }
}

TEST_F(GiStability, FurnaceRowSumsAreOne) {
  const Result r = runGi(ctx(), test::furnaceBox(1.0f, 0.5f, 1.0f), 1, bake::Compression::None);
  EXPECT_NEAR(r.bake.formFactorStats.rowSumMin, 1.0, 1e-6);
  EXPECT_NEAR(r.bake.formFactorStats.rowSumMax, 1.0, 1e-6);
}

TEST_F(GiStability, ZeroAlbedoGivesOneBounceOfEmissionOnly) {
  const Result r = runGi(ctx(), test::furnaceBox(1.0f, 0.0f, 1.0f), bake::kInfiniteBounces, bake::Compression::Block16);
  ASSERT_TRUE(finite(r.h));
  for (size_t i = 0; i < r.h.size(); ++i) {
    EXPECT_NEAR(r.b0[i].x, 1.0, 1e-6);
    EXPECT_NEAR(r.h[i].x, 1.0, 0.02);  // H = F e, rows sum to 1 (compressed)
  }
}

// Micrometre to kilometre boxes (patches from ~1e-7 to ~1e3 units): the same radiosity.
TEST_F(GiStability, ExtremeScalesStayFiniteAndCorrect) {
  for (float size : {1e-6f, 1e-3f, 1e3f, 1e5f}) {
    const Result r = runGi(ctx(), test::furnaceBox(size, 0.9f, 1.0f), bake::kInfiniteBounces, bake::Compression::None);
    ASSERT_TRUE(finite(r.h)) << size;
    double worst = 0;
    for (size_t i = 0; i < r.h.size(); ++i) worst = std::max(worst, std::abs((1.0 + 0.9 * r.h[i].x) / 10.0 - 1.0));
    EXPECT_LT(worst, 1e-3) << "box of side " << size;
  }
}

scene::Scene scaled(scene::Scene s, float k) {
  for (scene::Vertex& v : s.vertices) v.position *= k;
  s.bounds.min *= k;
  s.bounds.max *= k;
  for (scene::Light& l : s.lights) {
    l.position *= k;
    l.extentU *= k;
    l.extentV *= k;
    l.range *= k;
  }
  for (scene::Camera& c : s.cameras) {
    c.position *= k;
    c.znear *= k;
  }
  return s;
}

// The Cornell Box in millimetres, in metres (x 1e-3) and in micrometres (x 1e3): the same
// patches, form factors and light, hence the same image (lighting is scale-free: the area
// light's radiance is fixed).
TEST_F(GiStability, ScaledCornellBoxRendersTheSameImage) {
  const scene::Scene mm = scene::loadScene(scene::builtinCornellBoxPath());
  auto render = [&](const scene::Scene& source) {
    bake::BakeParams params;
    params.patches.targetCount = 300;
    params.formFactors.raysPerPatch = 512;
    scene::Scene renderScene;
    const bake::Bake b = bake::bakeScene(source, params, &renderScene);
    passes::Renderer r(ctx(), renderScene, {}, &b);
    passes::FrameParams p;
    p.camera = camera::initialCamera(renderScene);
    p.lights = camera::initialLights(renderScene);
    return r.renderOffscreen(p, {96, 96}, false).display;
  };
  const image::ImageRGBA8 ref = render(mm);
  for (float k : {1e-3f, 1e3f}) {
    const image::ImageRGBA8 img = render(scaled(mm, k));
    double sum = 0;
    int differing = 0;
    for (size_t i = 0; i < ref.pixels.size(); ++i) {
      const int d = std::abs(int(ref.pixels[i]) - int(img.pixels[i]));
      sum += d;
      if (d > 8) ++differing;
    }
    EXPECT_LT(sum / double(ref.pixels.size()), 0.5) << "scale " << k;
    EXPECT_LT(differing, int(ref.pixels.size() / 200)) << "scale " << k;  // shadow-edge texels at most
  }
}

}  // namespace
