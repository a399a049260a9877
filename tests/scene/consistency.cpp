// Consistency of the engine's direct light with the path-traced reference (docs/testing.md):
// the same camera, lights and materials, direct light only (forward shading without indirect
// light; the tracer with maxBounces 0), compared by SSIM on the display images (both HDR
// images through the same CPU display transform, so only the renderers differ) and on linear
// luminance, so that the GI accuracy comparison measures GI and not mismatched lights.
//
// "Apart from shadow-map edges": the mask is every pixel within kEdgeRadius pixels of a shadow
// boundary of the reference, where a boundary is a visibility step - the reference's fraction
// of unoccluded first-hit shadow rays (PathTraceResult::visibility) changes by more than
// kEdgeStep between 4-neighbours that both cast shadow rays. Soft penumbrae change by far less
// per pixel and stay in the measured set; hard edges (the sun's shadows, contact lines) are
// masked, as the shadow maps can only place them to within a texel or two. A SSIM window counts
// in the masked mean when its centre pixel is unmasked. The masked share is asserted to stay
// small (Cornell 0.4 %, Sponza 6 %). Linear luminance SSIM is also given with L from the
// surfaces (see compare()), as the default L is the Cornell light's own radiance.
//
// BOUNCE_TEST_IMAGES=DIR writes both display images, the visibility mask and the relative
// error image (metrics::relativeErrorImage, 0..50 %) there as PNGs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "engine/camera/scene_view.h"
#include "engine/camera/camera_pose.h"
#include "engine/colour/display_transform.h"
#include "engine/image/image.h"
#include "engine/image/image_io.h"
#include "engine/metrics/metrics.h"
#include "engine/pathtrace/path_tracer.h"
#include "engine/scene/scene.h"
#include "passes/renderer.h"
#include "tests/support/vulkan_test.h"
#include "tests/support/quad_scene.h"

using namespace bounce;

namespace {

constexpr float kEdgeStep = 0.25f;
constexpr int kEdgeRadius = 2;

struct Comparison {
  double displayAll = 0, displayMasked = 0, lumAll = 0, lumMasked = 0;
  double lumSurfaceMasked = 0;  // linear luminance with L from the lit surfaces only
  double maskedShare = 0;  // of the SSIM windows' centres
};

// Pixels within kEdgeRadius of a visibility step of the reference.
std::vector<uint8_t> shadowEdgeMask(const image::ImageRGBA32F& visibility) {
  const uint32_t W = visibility.width, H = visibility.height;
  std::vector<uint8_t> edge(size_t(W) * H, 0), mask(size_t(W) * H, 0);
  for (uint32_t y = 0; y < H; ++y)
    for (uint32_t x = 0; x < W; ++x) {
      // Alpha 0: no shadow ray (facing away from the light, background) - no shadow there.
      const float* p = visibility.at(x, y);
      auto step = [&](const float* q) { return p[3] > 0 && q[3] > 0 && std::abs(q[0] - p[0]) > kEdgeStep; };
      if ((x + 1 < W && step(visibility.at(x + 1, y))) || (y + 1 < H && step(visibility.at(x, y + 1)))) {
        edge[size_t(y) * W + x] = 1;
        if (x + 1 < W) edge[size_t(y) * W + x + 1] = 1;
        if (y + 1 < H) edge[size_t(y + 1) * W + x] = 1;
      }
    }
  for (uint32_t y = 0; y < H; ++y)
    for (uint32_t x = 0; x < W; ++x) {
      if (!edge[size_t(y) * W + x]) continue;
      for (int dy = -kEdgeRadius; dy <= kEdgeRadius; ++dy)
        for (int dx = -kEdgeRadius; dx <= kEdgeRadius; ++dx) {
          const int64_t xx = int64_t(x) + dx, yy = int64_t(y) + dy;
          if (xx >= 0 && yy >= 0 && xx < W && yy < H) mask[size_t(yy) * W + size_t(xx)] = 1;
        }
    }
  return mask;
}

// Mean of an SSIM map over the windows whose centre pixel is not masked.
double maskedMean(const metrics::SsimResult& r, const std::vector<uint8_t>& mask, uint32_t width,
                  size_t* maskedWindows = nullptr) {
  double sum = 0;
  size_t n = 0, masked = 0;
  for (uint32_t y = 0; y < r.mapHeight; ++y)
    for (uint32_t x = 0; x < r.mapWidth; ++x) {
      const size_t centre = size_t(y + metrics::kSsimWindowRadius) * width + x + metrics::kSsimWindowRadius;
      if (mask[centre]) {
        ++masked;
        continue;
      }
      sum += r.map[size_t(y) * r.mapWidth + x];
      ++n;
    }
  if (maskedWindows) *maskedWindows = masked;
  return n ? sum / double(n) : 0.0;
}

image::ImageRGBA8 toDisplay(const image::ImageRGBA32F& hdr, const colour::DisplayTransform& display) {
  image::ImageRGBA32F encoded = hdr;
  display.applyCpu(encoded.pixels.data(), encoded.pixelCount(), 0.0f);
  return image::quantizeToRgba8(encoded);
}

Comparison compare(const std::string& name, const image::ImageRGBA32F& engine,
                   const pathtrace::PathTraceResult& ref) {
  const colour::DisplayTransform display("Standard");
  const image::ImageRGBA8 de = toDisplay(engine, display), dr = toDisplay(ref.direct, display);
  const std::vector<uint8_t> mask = shadowEdgeMask(ref.visibility);
  const metrics::SsimResult sd = metrics::ssimDisplay(de, dr, true);
  const metrics::SsimResult sl = metrics::ssimLinearLuminance(engine, ref.direct, 0.0, true);
  Comparison c;
  c.displayAll = sd.mean;
  c.lumAll = sl.mean;
  size_t masked = 0;
  c.displayMasked = maskedMean(sd, mask, engine.width, &masked);
  c.lumMasked = maskedMean(sl, mask, engine.width);
  // The default L (p99.9 of the reference's luminance) is the light's own radiance where an
  // emitter covers more than 0.1 % of the image (the Cornell Box: 100x the walls), which makes
  // SSIM blind to everything else; L from the pixels that cast shadow rays (lit or shadowed
  // surfaces, no emitters, no background) measures the surfaces.
  std::vector<float> lum;
  for (size_t i = 0; i < ref.direct.pixelCount(); ++i)
    if (ref.visibility.pixels[i * 4 + 3] > 0) {
      const float* p = &ref.direct.pixels[i * 4];
      lum.push_back(float(metrics::linearLuminance(p[0], p[1], p[2])));
    }
  double surfaceRange = 1.0;
  if (!lum.empty()) {
    const size_t k = std::min(lum.size() - 1, size_t(0.999 * double(lum.size())));
    std::nth_element(lum.begin(), lum.begin() + k, lum.end());
    if (lum[k] > 0) surfaceRange = lum[k];
  }
  c.lumSurfaceMasked = maskedMean(metrics::ssimLinearLuminance(engine, ref.direct, surfaceRange, true), mask,
                                  engine.width);
  c.maskedShare = double(masked) / double(size_t(sd.mapWidth) * sd.mapHeight);
  std::printf("%s %ux%u, reference %u spp: display SSIM %.4f (%.4f apart from shadow edges), "
              "linear luminance SSIM %.4f (%.4f; with L of the surfaces %.4f); shadow-edge mask %.2f %% of "
              "the windows\n",
              name.c_str(), engine.width, engine.height, ref.samples, c.displayAll, c.displayMasked, c.lumAll,
              c.lumMasked, c.lumSurfaceMasked, 100 * c.maskedShare);
  if (const char* dir = std::getenv("BOUNCE_TEST_IMAGES")) {
    const std::filesystem::path out(dir);
    std::filesystem::create_directories(out);
    image::writePng(out / (name + "_engine_direct.png"), de);
    image::writePng(out / (name + "_reference_direct.png"), dr);
    image::writePng(out / (name + "_error.png"), metrics::relativeErrorImage(engine, ref.direct, 0.5));
    image::ImageRGBA8 m(engine.width, engine.height);
    for (size_t i = 0; i < mask.size(); ++i) {
      const uint8_t v = uint8_t(std::lround(255 * std::clamp(ref.visibility.pixels[i * 4], 0.0f, 1.0f)));
      m.pixels[i * 4] = mask[i] ? 255 : v;
      m.pixels[i * 4 + 1] = mask[i] ? 0 : v;
      m.pixels[i * 4 + 2] = mask[i] ? 0 : v;
      m.pixels[i * 4 + 3] = 255;
    }
    image::writePng(out / (name + "_visibility_mask.png"), m);
  }
  return c;
}

class Consistency : public test::VulkanTest {};

TEST_F(Consistency, CornellBoxDirectLightMatchesTheReference) {
  const scene::Scene scene = scene::loadScene(scene::builtinCornellBoxPath());
  constexpr uint32_t kSize = 512;
  passes::Renderer renderer(ctx(), scene);
  passes::FrameParams params;
  params.camera = camera::initialCamera(scene);
  params.lights = camera::initialLights(scene);
  params.indirect = false;
  const image::ImageRGBA32F engine = renderer.renderOffscreen(params, {kSize, kSize}, true).hdr;

  pathtrace::PathTraceSettings s;
  s.width = s.height = kSize;
  s.spp = 256;
  s.maxBounces = 0;
  s.seed = 4;
  const pathtrace::PathTracer tracer(scene);
  const pathtrace::PathTraceResult ref = tracer.render(params.camera, params.lights, s);
  ASSERT_EQ(ref.samples, s.spp);
  const Comparison c = compare("cornell", engine, ref);
  EXPECT_LT(c.maskedShare, 0.10);
  EXPECT_GE(c.displayMasked, 0.98);
  EXPECT_GE(c.lumMasked, 0.98);
  EXPECT_GE(c.lumSurfaceMasked, 0.98);

  // The comparison sees shadows: hard shadows from the light's centre alone (one cube map,
  // what the engine did before) are measurably further from the reference.
  passes::RendererSettings hardSettings;
  hardSettings.shadows.areaSamples = 1;
  passes::Renderer hardRenderer(ctx(), scene, hardSettings);
  const Comparison hard =
      compare("cornell_hard", hardRenderer.renderOffscreen(params, {kSize, kSize}, true).hdr, ref);
  EXPECT_LT(hard.displayMasked, c.displayMasked - 0.01);
  EXPECT_LT(hard.lumSurfaceMasked, c.lumSurfaceMasked - 0.002);
}

TEST_F(Consistency, SponzaDirectLightMatchesTheReference) {
  const std::string path = test::sharedPath("content/sponza/Sponza.gltf");
  if (path.empty()) GTEST_SKIP() << "../shared/content/sponza is absent: Sponza consistency skipped";
  const scene::Scene scene = scene::loadScene(path);
  constexpr uint32_t W = 1280, H = 720;
  passes::Renderer renderer(ctx(), scene);
  passes::FrameParams params;
  params.camera = camera::initialCamera(scene);
  params.lights = camera::initialLights(scene);
  params.indirect = false;
  const image::ImageRGBA32F engine = renderer.renderOffscreen(params, {W, H}, true).hdr;

  // The default sun is a directional light and camera rays go through pixel centres: every
  // sample is the same path, so one sample is the converged direct image.
  pathtrace::PathTraceSettings s;
  s.width = W;
  s.height = H;
  s.spp = 1;
  s.maxBounces = 0;
  const pathtrace::PathTracer tracer(scene);
  const pathtrace::PathTraceResult ref = tracer.render(params.camera, params.lights, s);
  const Comparison c = compare("sponza", engine, ref);
  EXPECT_LT(c.maskedShare, 0.10);
  EXPECT_GE(c.displayMasked, 0.98);
  EXPECT_GE(c.lumMasked, 0.98);
  EXPECT_GE(c.lumSurfaceMasked, 0.98);
}

// --- the reference's two additions the comparison relies on, on scenes built in code ---------

using Builder = test::QuadScene;

camera::CameraPose lookingDown(float height, float yfovDegrees) {
  camera::CameraPose pose;
  pose.position = {0, 0, height};
  pose.orientation = *camera::lookAlong({0, 0, -1}, {0, 1, 0});
  pose.yfov = glm::radians(yfovDegrees);
  return pose;
}

scene::Light sunFromAbove() {
  scene::Light sun;
  sun.type = scene::LightType::Directional;
  sun.direction = {0, 0, -1};
  sun.intensity = float(3.14159265358979);  // radiance = albedo on a surface facing it
  return sun;
}

// A floor under a sun, half of it shadowed by a quad above the camera: visibility 0 there, 1 in
// the sun, alpha 0 (no shadow ray) on the background.
TEST(ConsistencyReference, VisibilityImageMarksShadowsAndPixelsWithoutShadowRays) {
  Builder b;
  const uint32_t white = b.material(glm::vec3(0.8f));
  b.quad({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, white);
  b.quad({-1, 0, 5}, {1, 0, 0}, {0, 2, 0}, white);  // over x < 0, behind the camera
  pathtrace::PathTraceSettings s;
  s.width = s.height = 64;
  s.spp = 2;
  s.maxBounces = 0;
  const pathtrace::PathTracer tracer(b.s);
  const pathtrace::PathTraceResult r = tracer.render(lookingDown(3.0f, 60.0f), {sunFromAbove()}, s);
  int shadowed = 0, lit = 0, background = 0;
  for (uint32_t y = 0; y < 64; ++y)
    for (uint32_t x = 0; x < 64; ++x) {
      // The floor spans +-1 / (3 tan 30 deg) of the half image: pixels 14..49.
      const double fx = (x + 0.5) / 32.0 - 1.0, fy = (y + 0.5) / 32.0 - 1.0;
      const double half = 1.0 / (3.0 * std::tan(0.5236));
      const float* v = r.visibility.at(x, y);
      if (std::abs(fx) > half + 0.04 || std::abs(fy) > half + 0.04) {
        EXPECT_EQ(v[3], 0.0f) << x << "," << y;
        background += v[3] == 0.0f;
      } else if (std::abs(fx) < half - 0.04 && std::abs(fy) < half - 0.04 && std::abs(fx) > 0.04) {
        EXPECT_EQ(v[3], 1.0f) << x << "," << y;
        EXPECT_EQ(v[0], fx < 0 ? 0.0f : 1.0f) << x << "," << y;
        (fx < 0 ? shadowed : lit) += 1;
        EXPECT_NEAR(r.direct.at(x, y)[0], fx < 0 ? 0.0 : 0.8, 1e-4) << x << "," << y;
      }
    }
  EXPECT_GT(shadowed, 400);
  EXPECT_GT(lit, 400);
  EXPECT_GT(background, 1000);
}

// A one-texel checkerboard seen at about 9 texels per pixel: camera rays filter it over the mip chain
// to its mean (the GPU's trilinear filter), where level-0 sampling at pixel centres aliases.
TEST(ConsistencyReference, CameraRaysFilterMinifiedTexturesOverTheMipChain) {
  Builder b;
  scene::Texture checker;
  checker.name = "checker";
  checker.width = checker.height = 256;
  checker.rgba8.resize(256 * 256 * 4);
  for (uint32_t y = 0; y < 256; ++y)
    for (uint32_t x = 0; x < 256; ++x) {
      uint8_t* p = &checker.rgba8[(y * 256 + x) * 4];
      p[0] = p[1] = p[2] = ((x + y) & 1) ? 255 : 0;
      p[3] = 255;
    }
  b.s.textures.push_back(checker);
  b.quad({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, b.material(glm::vec3(1.0f), glm::vec3(0), false, 0));
  const pathtrace::PathTracer tracer(b.s);
  auto floorStats = [&](bool footprint) {
    pathtrace::PathTraceSettings s;
    s.width = s.height = 64;
    s.spp = 1;
    s.maxBounces = 0;
    s.textureFootprint = footprint;
    // The floor's 2 units over 29 pixels (3.81 tan 30 deg = 2.2): 256 texels / 29 = 8.8 per pixel,
    // so pixel centres fall at ever different places within the texels.
    const pathtrace::PathTraceResult r = tracer.render(lookingDown(3.8105f, 60.0f), {sunFromAbove()}, s);
    double sum = 0, sum2 = 0;
    int n = 0;
    for (uint32_t y = 18; y < 46; ++y)
      for (uint32_t x = 18; x < 46; ++x) {
        const double v = r.direct.at(x, y)[1];
        sum += v;
        sum2 += v * v;
        ++n;
      }
    const double mean = sum / n;
    return std::pair<double, double>(mean, std::sqrt(std::max(0.0, sum2 / n - mean * mean)));
  };
  const auto [meanFiltered, sdFiltered] = floorStats(true);
  const auto [meanPoint, sdPoint] = floorStats(false);
  std::printf("checker at 8.8 texels per pixel: filtered mean %.4f sd %.4f, level 0 mean %.4f sd %.4f\n",
              meanFiltered, sdFiltered, meanPoint, sdPoint);
  EXPECT_NEAR(meanFiltered, 0.5, 0.01);  // the mean of 0 and 1 in linear colour
  EXPECT_LT(sdFiltered, 0.01);
  EXPECT_GT(sdPoint, 0.1);  // aliasing: pixel centres land on black, white and between
}

}  // namespace
