// Crytek Sponza (../shared/content/sponza) renders headless at 1920x1080 and 3840x2160 with
// zero validation messages, textured and lit. Skips when ../shared is absent.
#include <gtest/gtest.h>

#include <chrono>

#include "engine/camera/scene_view.h"
#include "engine/scene/scene.h"
#include "passes/renderer.h"
#include "tests/support/vulkan_test.h"

using namespace bounce;

class SponzaRender : public test::VulkanTest {};

TEST_F(SponzaRender, RendersAt1080pAnd4K) {
  const std::string path = test::sharedPath("content/sponza/Sponza.gltf");
  if (path.empty()) GTEST_SKIP() << "../shared/content/sponza is absent: Sponza tests skipped";
  const scene::Scene scene = scene::loadScene(path);
  passes::Renderer renderer(ctx(), scene);
  passes::FrameParams params;
  params.camera = camera::initialCamera(scene);
  params.lights = camera::initialLights(scene);
  for (VkExtent2D size : {VkExtent2D{1920, 1080}, VkExtent2D{3840, 2160}}) {
    const auto t0 = std::chrono::steady_clock::now();
    const passes::FrameImages img = renderer.renderOffscreen(params, size, false);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ASSERT_EQ(img.display.width, size.width);
    ASSERT_EQ(img.display.height, size.height);
    // Lit and textured: a good share of bright pixels and many distinct colours.
    size_t bright = 0;
    std::vector<bool> seen(1 << 15, false);
    size_t distinct = 0;
    for (size_t i = 0; i < img.display.pixels.size(); i += 4) {
      const uint8_t* p = &img.display.pixels[i];
      if (p[0] + p[1] + p[2] > 150) ++bright;
      const uint32_t key = (p[0] >> 3) << 10 | (p[1] >> 3) << 5 | (p[2] >> 3);
      if (!seen[key]) {
        seen[key] = true;
        ++distinct;
      }
    }
    const double brightShare = double(bright) / (size.width * size.height);
    std::printf("%ux%u: %.0f ms, %.1f %% bright pixels, %zu distinct colours\n", size.width, size.height, ms,
                100 * brightShare, distinct);
    EXPECT_GT(brightShare, 0.05);
    EXPECT_GT(distinct, 500u);
  }
}
