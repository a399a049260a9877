// GLSL of the display transform compiles for Vulkan; runtime GLSL compiler errors are
// readable (engine/colour/display_transform.h, engine/vk/glsl_compiler.h). No GPU needed.
#include <gtest/gtest.h>

#include <string>
#include <thread>

#include "engine/colour/display_transform.h"
#include "engine/colour/ocio_config.h"
#include "engine/error.h"
#include "engine/vk/glsl_compiler.h"

using namespace bounce;

namespace {

constexpr uint32_t kSpirvMagic = 0x07230203;

std::string fragmentShader(const std::string& displayGlsl, bool useParamsBlock) {
  return "#version 450\n"
         "layout(location = 0) in vec4 inColour;\n"
         "layout(location = 0) out vec4 outColour;\n" +
         displayGlsl +
         (useParamsBlock ? "void main() { outColour = bounceDisplay(inColour); }\n"
                         : "void main() { outColour = bounceDisplay(inColour, 2.0); }\n");
}

}  // namespace

TEST(ColourGlsl, EveryViewCompilesForVulkan) {
  for (const std::string& view : colour::displayViews()) {
    colour::DisplayTransform t(view);
    std::string glsl = t.glslFunction();
    EXPECT_NE(glsl.find("layout(set = 0, binding = 8, std140) uniform BounceDisplayParams"),
              std::string::npos);
    std::vector<uint32_t> spirv =
        vk::compileGlsl(fragmentShader(glsl, true), VK_SHADER_STAGE_FRAGMENT_BIT, "display_" + view);
    ASSERT_GT(spirv.size(), 5u) << view;
    EXPECT_EQ(spirv[0], kSpirvMagic) << view;
  }
}

TEST(ColourGlsl, BindingIsConfigurableAndBlockOptional) {
  colour::DisplayTransform t("ACES");
  std::string glsl = t.glslFunction({.set = 2, .binding = 5});
  EXPECT_NE(glsl.find("layout(set = 2, binding = 5, std140)"), std::string::npos);
  EXPECT_FALSE(vk::compileGlsl(fragmentShader(glsl, true), VK_SHADER_STAGE_FRAGMENT_BIT, "aces25").empty());

  std::string noBlock = t.glslFunction({.paramsBlock = false});
  EXPECT_EQ(noBlock.find("uniform"), std::string::npos);
  EXPECT_FALSE(vk::compileGlsl(fragmentShader(noBlock, false), VK_SHADER_STAGE_FRAGMENT_BIT, "aces_push").empty());
  // Without the block the one-argument form does not exist.
  EXPECT_THROW(vk::compileGlsl(fragmentShader(noBlock, true), VK_SHADER_STAGE_FRAGMENT_BIT, "aces_missing"),
               Error);
}

TEST(ColourGlsl, CompileErrorNamesShaderAndLine) {
  const std::string source =
      "#version 450\n"
      "layout(local_size_x = 1) in;\n"
      "void main() {\n"
      "  float x = undefinedThing * 2.0;\n"  // line 4
      "}\n";
  try {
    vk::compileGlsl(source, VK_SHADER_STAGE_COMPUTE_BIT, "broken_test_shader");
    FAIL() << "no error for a broken shader";
  } catch (const Error& e) {
    std::string msg = e.what();
    EXPECT_NE(msg.find("broken_test_shader:4:"), std::string::npos) << msg;
    EXPECT_NE(msg.find("undefinedThing"), std::string::npos) << msg;
  }
}

TEST(ColourGlsl, BareUniformsAreRejectedAsVulkanRequires) {
  // The reason OCIO's raw GLSL 4.0 output cannot be pasted in as is when it has uniforms.
  const std::string source =
      "#version 450\n"
      "layout(local_size_x = 1) in;\n"
      "uniform float bare;\n"
      "layout(set = 0, binding = 0) buffer B { float v; } b;\n"
      "void main() { b.v = bare; }\n";
  EXPECT_THROW(vk::compileGlsl(source, VK_SHADER_STAGE_COMPUTE_BIT, "bare_uniform"), Error);
}

TEST(ColourGlsl, CompilesFromSeveralThreads) {
  colour::DisplayTransform t("Standard");
  const std::string source = fragmentShader(t.glslFunction(), true);
  std::vector<uint32_t> results[4];
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i)
    threads.emplace_back([&, i] { results[i] = vk::compileGlsl(source, VK_SHADER_STAGE_FRAGMENT_BIT, "mt"); });
  for (auto& th : threads) th.join();
  for (int i = 1; i < 4; ++i) EXPECT_EQ(results[i], results[0]);
  EXPECT_EQ(results[0][0], kSpirvMagic);
}
