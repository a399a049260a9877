// Whole frames of the built-in Cornell Box through the frame graph on lavapipe, checked
// against a CPU reference of the forward pass's direct light: Lambert's polygon irradiance
// from the area light times visibility by ray casting, at surface points away from shadow
// edges. Also the published camera's layout (red left, green right, light on the ceiling)
// and the compiled plan (shadow maps only when lights change).
#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "engine/camera/scene_view.h"
#include "engine/scene/scene.h"
#include "passes/renderer.h"
#include "tests/support/direct_reference.h"
#include "tests/support/vulkan_test.h"

using namespace bounce;

namespace {

using test::hitsAny;
using test::kPi;
using test::quadIrradiance;

struct Surface {
  const char* name;
  glm::dvec3 origin, du, dv, normal;  // points origin + s du + t dv, s,t in [0,1]
  glm::dvec3 albedo;
};

class CornellFrame : public test::VulkanTest {
 protected:
  void SetUp() override {
    VulkanTest::SetUp();
    scene_ = scene::loadScene(scene::builtinCornellBoxPath());
  }
  scene::Scene scene_;
};

TEST_F(CornellFrame, DirectLightMatchesCpuReferenceAwayFromShadowEdges) {
  passes::Renderer renderer(ctx(), scene_);
  passes::FrameParams params;
  params.camera = camera::initialCamera(scene_);
  params.lights = camera::initialLights(scene_);
  ASSERT_EQ(params.lights.size(), 1u);
  const scene::Light& light = params.lights[0];
  ASSERT_EQ(light.type, scene::LightType::Area);
  const uint32_t W = 256, H = 256;
  const passes::FrameImages img = renderer.renderOffscreen(params, {W, H}, true);
  const glm::mat4 viewProj = params.camera.projection(1.0f, camera::nearPlane(scene_), 0.0f) * params.camera.view();
  const glm::dvec3 radiance = glm::dvec3(light.color) * double(light.intensity);
  const glm::dvec3 white(0.885809, 0.698859, 0.666422), red(0.570068, 0.0430135, 0.0443706),
      green(0.105421, 0.37798, 0.076425);
  const Surface surfaces[] = {
      {"floor", {20, 0, 20}, {510, 0, 0}, {0, 0, 520}, {0, 1, 0}, white},
      {"back wall", {20, 20, 559.2}, {510, 0, 0}, {0, 500, 0}, {0, 0, -1}, white},
      {"green wall", {0, 20, 20}, {0, 0, 520}, {0, 500, 0}, {1, 0, 0}, green},
  };
  const glm::dvec3 camera = params.camera.position;
  int compared = 0, lit = 0, shadowed = 0;
  double worst = 0;
  for (const Surface& s : surfaces) {
    for (int j = 0; j <= 12; ++j)
      for (int i = 0; i <= 12; ++i) {
        const glm::dvec3 x = s.origin + s.du * (i / 12.0) + s.dv * (j / 12.0);
        auto seen = [&](glm::dvec3 p) {
          const glm::dvec3 toCam = camera - p;
          return !hitsAny(scene_, p + s.normal * 1e-3, glm::normalize(toCam), 1e-3, glm::length(toCam));
        };
        // Away from shadow and silhouette edges: x and the points 12 mm around it agree on
        // how much of the light they see (the visibility of its stratified shadow points,
        // test::areaVisibility, as the shadow maps estimate it) and on seeing the camera.
        auto visible = [&](glm::dvec3 p) {
          return test::areaVisibility(scene_, p, s.normal, light, passes::ShadowSettings{}.areaSamples, 1e-3);
        };
        if (!seen(x)) continue;
        const double v0 = visible(x);
        bool edge = false;
        for (int k = 0; k < 8 && !edge; ++k) {
          const double a = k * kPi / 4;
          const glm::dvec3 off = glm::normalize(s.du) * std::cos(a) * 12.0 + glm::normalize(s.dv) * std::sin(a) * 12.0;
          edge = visible(x + off) != v0 || !seen(x + off);
        }
        if (edge) continue;
        const glm::vec4 clip = viewProj * glm::vec4(glm::vec3(x), 1.0f);
        const double px = (clip.x / clip.w * 0.5 + 0.5) * W, py = (clip.y / clip.w * 0.5 + 0.5) * H;
        if (px < 2 || py < 2 || px > W - 3 || py > H - 3) continue;
        const float* pixel = &img.hdr.pixels[(size_t(py) * W + size_t(px)) * 4];
        const glm::dvec3 expected = s.albedo / kPi * radiance * v0 * quadIrradiance(x, s.normal, light);
        const glm::dvec3 got(pixel[0], pixel[1], pixel[2]);
        for (int c = 0; c < 3; ++c) {
          const double err = std::abs(got[c] - expected[c]) / std::max(expected[c], 0.02 * radiance[c] * s.albedo[c]);
          worst = std::max(worst, err);
          EXPECT_LT(err, 0.06) << s.name << " point (" << x.x << "," << x.y << "," << x.z << ") channel " << c
                               << ": rendered " << got[c] << ", CPU reference " << expected[c];
        }
        ++compared;
        lit += v0 == 1.0;
        shadowed += v0 == 0.0;
      }
  }
  EXPECT_GT(lit, 60);
  EXPECT_GT(shadowed, 5);  // both blocks cast shadows the reference agrees with
  std::printf("compared %d points (%d lit, %d shadowed), worst relative error %.4f\n", compared, lit, shadowed, worst);
}

TEST_F(CornellFrame, PublishedCameraShowsRedLeftGreenRightLightOnCeiling) {
  passes::Renderer renderer(ctx(), scene_);
  passes::FrameParams params;
  params.camera = camera::initialCamera(scene_);
  params.lights = camera::initialLights(scene_);
  const uint32_t W = 128, H = 128;
  const passes::FrameImages img = renderer.renderOffscreen(params, {W, H}, true);
  auto at = [&](double fx, double fy) {
    const float* p = &img.hdr.pixels[(size_t(fy * H) * W + size_t(fx * W)) * 4];
    return glm::dvec3(p[0], p[1], p[2]);
  };
  const glm::dvec3 left = at(0.06, 0.5), right = at(0.94, 0.5), light = at(0.5, 0.14);
  EXPECT_GT(left.r, 4 * left.g) << "red wall on the left";
  EXPECT_GT(right.g, 2 * right.r) << "green wall on the right";
  EXPECT_GT(light.r, 10.0) << "the light's emitted radiance near the top centre";
  // The display image is the OCIO encoding of the HDR one: spot-check one pixel.
  const uint8_t* d = &img.display.pixels[(size_t(0.5 * H) * W + size_t(0.06 * W)) * 4];
  EXPECT_GT(d[0], d[1]);
}

TEST_F(CornellFrame, StaticLightsRenderShadowMapsOnceAndEveryPassIsTimed) {
  passes::Renderer renderer(ctx(), scene_);
  passes::FrameParams params;
  params.camera = camera::initialCamera(scene_);
  params.lights = camera::initialLights(scene_);
  renderer.renderOffscreen(params, {64, 64}, false);
  EXPECT_NE(renderer.plan().findPass("shadow maps"), nullptr);
  renderer.renderOffscreen(params, {64, 64}, false);
  EXPECT_EQ(renderer.plan().findPass("shadow maps"), nullptr) << "unchanged lights must not re-render shadows";
  EXPECT_EQ(renderer.plan().findPass("readback hdr"), nullptr);
  const std::vector<std::string> names = renderer.plan().passNames();
  ASSERT_EQ(renderer.timings().size(), names.size());
  for (size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(renderer.timings()[i].name, names[i]);
    EXPECT_GE(renderer.timings()[i].durationMs, 0.0);
  }
  params.lights[0].position.x += 10.0f;  // a moved light re-renders its shadows
  renderer.renderOffscreen(params, {64, 64}, false);
  EXPECT_NE(renderer.plan().findPass("shadow maps"), nullptr);
}

TEST_F(CornellFrame, IndirectIrradianceInputIsMultipliedByThePixelsAlbedoAndToggles) {
  passes::Renderer renderer(ctx(), scene_);
  passes::FrameParams params;
  params.camera = camera::initialCamera(scene_);
  params.lights = camera::initialLights(scene_);
  const glm::vec4 e(3.0f, 2.0f, 1.0f, 0.0f);  // a uniform incident irradiance
  std::vector<glm::vec4> indirect(renderer.gpuScene().vertexCount(), e);
  renderer.indirectIrradiance().upload(indirect.data(), indirect.size() * sizeof(glm::vec4));
  const uint32_t W = 128, H = 128;
  params.indirect = false;
  const passes::FrameImages off = renderer.renderOffscreen(params, {W, H}, true);
  params.indirect = true;
  const passes::FrameImages on = renderer.renderOffscreen(params, {W, H}, true);
  // Red wall on the left, green on the right: the added radiance is albedo / pi * E.
  const struct {
    double fx;
    glm::dvec3 albedo;
  } probes[] = {{0.06, {0.570068, 0.0430135, 0.0443706}}, {0.94, {0.105421, 0.37798, 0.076425}}};
  for (const auto& probe : probes) {
    const size_t i = (size_t(0.5 * H) * W + size_t(probe.fx * W)) * 4;
    for (int c = 0; c < 3; ++c) {
      const double added = double(on.hdr.pixels[i + c]) - double(off.hdr.pixels[i + c]);
      const double expected = probe.albedo[c] / kPi * e[c];
      EXPECT_NEAR(added, expected, 0.01 * expected + 2e-3) << "probe x " << probe.fx << " channel " << c;
    }
  }
}

}  // namespace
