// SPIR-V reflection (engine/vk/spirv_reflect.h) against every compute shader of the product -
// the binding lists and push-constant sizes the GI passes (passes/radiosity) write by hand -
// the frame graph's test shaders, a fragment shader, shaders compiled here for each descriptor
// type and block layout, and malformed words. No GPU: glslang compiles, nothing is created.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "engine/error.h"
#include "engine/vk/glsl_compiler.h"
#include "engine/vk/spirv_reflect.h"
#include "shaders/shared.h"

#include "forward_frag.spv.h"
#include "gi_bounce_comp.spv.h"
#include "gi_bounce_sparse_comp.spv.h"
#include "gi_first_bounce_comp.spv.h"
#include "gi_gather_comp.spv.h"
#include "gi_gather_dense_comp.spv.h"
#include "gi_gather_wide_comp.spv.h"
#include "gi_inject_comp.spv.h"
#include "gi_radiosity_comp.spv.h"
#include "gi_spread_comp.spv.h"
#include "gi_spread_wide_comp.spv.h"
#include "gi_local_emission_comp.spv.h"
#include "gi_local_far_clusters_comp.spv.h"
#include "gi_local_far_irradiance_comp.spv.h"
#include "gi_local_gather_comp.spv.h"
#include "gi_local_gather_half_comp.spv.h"
#include "gi_local_irradiance_comp.spv.h"
#include "gi_temporal_comp.spv.h"
#include "gi_temporal_prep_comp.spv.h"
#include "gi_vertex_gather_comp.spv.h"
#include "test_fg_accumulate_comp.spv.h"
#include "test_fg_fill_comp.spv.h"
#include "test_fg_image_add_comp.spv.h"
#include "test_fg_to_image_comp.spv.h"

using namespace bounce;

namespace {

constexpr VkDescriptorType SB = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
constexpr VkDescriptorType UB = VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
constexpr VkDescriptorType UTB = VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
constexpr VkDescriptorType CIS = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
constexpr VkDescriptorType SI = VK_DESCRIPTOR_TYPE_STORAGE_IMAGE;
constexpr uint32_t kGiPush = sizeof(gpu::GiPush), kTemporalPush = sizeof(gpu::GiTemporalPush);

// A shader's expected layout: bindings 0, 1, ... of these types, one descriptor each.
struct Layout {
  const char* name;
  std::span<const uint32_t> spirv;
  std::vector<VkDescriptorType> types;
  uint32_t pushConstantBytes;
  std::array<uint32_t, 3> localSize;
};

void expectLayout(const Layout& e) {
  SCOPED_TRACE(e.name);
  const vk::SpirvReflection r = vk::reflectSpirv(e.spirv, e.name);
  EXPECT_EQ(r.stage, VK_SHADER_STAGE_COMPUTE_BIT);
  ASSERT_EQ(r.bindings.size(), e.types.size());
  for (uint32_t i = 0; i < e.types.size(); ++i) {
    EXPECT_EQ(r.bindings[i].binding, i);
    EXPECT_EQ(r.bindings[i].type, e.types[i]) << "binding " << i;
    EXPECT_EQ(r.bindings[i].count, 1u) << "binding " << i;
    EXPECT_EQ(r.bindings[i].stages, VkShaderStageFlags(VK_SHADER_STAGE_COMPUTE_BIT)) << "binding " << i;
  }
  EXPECT_EQ(r.pushConstantBytes, e.pushConstantBytes);
  EXPECT_EQ(r.localSize, e.localSize);
}

vk::SpirvReflection reflectGlsl(const std::string& body, VkShaderStageFlagBits stage = VK_SHADER_STAGE_COMPUTE_BIT) {
  const std::string source = "#version 450\n" + body;
  return vk::reflectSpirv(vk::compileGlsl(source, stage, "reflect test"), "reflect test");
}

// The message reflectSpirv throws for `words` (empty when it does not throw).
std::string errorOf(std::span<const uint32_t> words) {
  try {
    vk::reflectSpirv(words, "broken shader");
  } catch (const Error& e) {
    return e.what();
  }
  return {};
}

// Word index of the first instruction with `opcode` whose word `operand` is `value` (any
// value when operand is 0), after the 5-word header; -1 if none.
long findInstruction(std::span<const uint32_t> words, uint32_t opcode, size_t operand = 0, uint32_t value = 0) {
  for (size_t at = 5; at < words.size(); at += words[at] >> 16) {
    const size_t count = words[at] >> 16;
    if (count == 0) break;
    if ((words[at] & 0xffffu) == opcode && (operand == 0 || (operand < count && words[at + operand] == value)))
      return long(at);
  }
  return -1;
}

constexpr uint32_t kOpTypeImage = 25, kOpDecorate = 71, kDecorationDescriptorSet = 34;

}  // namespace

// The lists the GI passes (passes/radiosity) give createComputePipeline, shader by shader
// (gather and spread in both variants), with sizeof of the push structs the passes push.
TEST(SpirvReflect, ProductComputeShadersMatchTheirHandWrittenBindings) {
  const std::vector<Layout> shaders = {
      {"gi gather", spv_gi_gather_comp, {SB, SB, UTB, UB, SB, SB}, kGiPush, {16, 1, 1}},
      {"gi gather wide", spv_gi_gather_wide_comp, {SB, SB, UTB, UTB, SB, SB}, kGiPush, {16, 1, 1}},
      {"gi gather dense", spv_gi_gather_dense_comp, {SB, SB, SB, SB, SB}, kGiPush, {64, 1, 1}},
      {"gi bounce sparse", spv_gi_bounce_sparse_comp, {SB, UTB, UTB, UTB, SB, SB, SB}, kGiPush, {64, 1, 1}},
      {"gi bounce", spv_gi_bounce_comp, {UTB, UTB, UTB, SB, SB, SB}, kGiPush, {64, 1, 1}},
      {"gi first bounce", spv_gi_first_bounce_comp, {SB, UTB, UTB, SB}, kGiPush, {64, 1, 1}},
      {"gi inject", spv_gi_inject_comp, {UB, CIS, CIS, SB, SB, SB, SB, SB, SB}, kGiPush, {64, 1, 1}},
      {"gi spread", spv_gi_spread_comp, {SB, UB, SB}, kGiPush, {64, 1, 1}},
      {"gi spread wide", spv_gi_spread_wide_comp, {SB, SB, SB}, kGiPush, {64, 1, 1}},
      {"gi radiosity", spv_gi_radiosity_comp, {SB, SB, SB, SB}, kGiPush, {64, 1, 1}},
      {"gi vertex gather", spv_gi_vertex_gather_comp, {SB, UTB, UTB, SB}, kGiPush, {64, 1, 1}},
      {"gi temporal prep", spv_gi_temporal_prep_comp, {SB, SB, SB, SB, SB}, kTemporalPush, {256, 1, 1}},
      {"gi temporal", spv_gi_temporal_comp, {SB, SB, SB, SB, SB, SB, SB, SB, SB, SB, SB}, kTemporalPush, {64, 1, 1}},
      {"gi local emission", spv_gi_local_emission_comp, {SB, SB, SB, SB, SB, SB, SB, SB}, kGiPush, {64, 1, 1}},
      {"gi local gather", spv_gi_local_gather_comp, {SB, SB, SB, SB, SB}, kGiPush, {64, 1, 1}},
      {"gi local irradiance", spv_gi_local_irradiance_comp, {SB, SB, SB, SB, SB, SB, SB, SB}, kGiPush, {64, 1, 1}},
      {"gi local far clusters", spv_gi_local_far_clusters_comp, {SB, SB, SB, SB}, kGiPush, {64, 1, 1}},
      {"gi local far irradiance", spv_gi_local_far_irradiance_comp, {SB, SB, SB, SB, SB, SB, SB}, kGiPush, {64, 1, 1}},
      {"gi local gather half", spv_gi_local_gather_half_comp, {SB, SB, SB, SB, SB, SB}, kGiPush, {64, 1, 1}},
  };
  for (const Layout& s : shaders) expectLayout(s);
  EXPECT_EQ(kGiPush, 32u);
  EXPECT_EQ(kTemporalPush, 64u);
}

// The frame graph's own test shaders (tests/vulkan/framegraph_run.cpp lists them by hand).
TEST(SpirvReflect, FrameGraphTestShaders) {
  expectLayout({"fill", spv_test_fg_fill_comp, {SB}, 12, {64, 1, 1}});
  expectLayout({"to image", spv_test_fg_to_image_comp, {SB, SI}, 8, {8, 8, 1}});
  expectLayout({"image add", spv_test_fg_image_add_comp, {CIS, SI}, 4, {8, 8, 1}});
  expectLayout({"accumulate", spv_test_fg_accumulate_comp, {SB, SB}, 8, {64, 1, 1}});
}

TEST(SpirvReflect, FragmentShaderStageGapsAndPushBlock) {
  const vk::SpirvReflection r = vk::reflectSpirv(spv_forward_frag, "forward.frag");
  EXPECT_EQ(r.stage, VK_SHADER_STAGE_FRAGMENT_BIT);
  ASSERT_EQ(r.bindings.size(), 4u);  // binding 1 (the indirect light) is the vertex shader's
  const uint32_t expectedBinding[] = {0, 2, 3, 4};
  const VkDescriptorType expectedType[] = {UB, CIS, CIS, CIS};
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(r.bindings[i].binding, expectedBinding[i]);
    EXPECT_EQ(r.bindings[i].type, expectedType[i]);
    EXPECT_EQ(r.bindings[i].stages, VkShaderStageFlags(VK_SHADER_STAGE_FRAGMENT_BIT));
  }
  EXPECT_EQ(r.pushConstantBytes, sizeof(gpu::MaterialPush));
  EXPECT_EQ(r.localSize, (std::array<uint32_t, 3>{0, 0, 0}));
}

TEST(SpirvReflect, EveryDescriptorTypeAndArrayCounts) {
  const vk::SpirvReflection r = reflectGlsl(R"(
    #extension GL_EXT_nonuniform_qualifier : require
    layout(local_size_x = 4, local_size_y = 2, local_size_z = 3) in;
    layout(set = 0, binding = 0) uniform sampler s;
    layout(set = 0, binding = 1) uniform texture2D t[3];
    layout(set = 0, binding = 2) uniform sampler2D combined[2][2];
    layout(set = 0, binding = 3, rgba8) uniform readonly image2D img;
    layout(set = 0, binding = 4) uniform samplerBuffer uniformTexels;
    layout(set = 0, binding = 5, r32f) uniform imageBuffer storageTexels;
    layout(set = 0, binding = 6) uniform U { vec4 u; };
    layout(set = 0, binding = 7) buffer S { vec4 data[]; };
    layout(set = 0, binding = 9) buffer Many { float v; } many[];
    void main() {
      vec4 c = texture(sampler2D(t[1], s), vec2(0)) + texture(combined[1][0], vec2(0)) + imageLoad(img, ivec2(0)) +
               texelFetch(uniformTexels, 0) + u;
      imageStore(storageTexels, 0, c);
      data[0] = c + vec4(many[nonuniformEXT(2)].v);
    })");
  const std::vector<std::pair<VkDescriptorType, uint32_t>> expected = {
      {VK_DESCRIPTOR_TYPE_SAMPLER, 1},        {VK_DESCRIPTOR_TYPE_SAMPLED_IMAGE, 3},
      {CIS, 4},                               {SI, 1},
      {UTB, 1},                               {VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER, 1},
      {UB, 1},                                {SB, 1},
      {SB, 0}};  // 0: runtime-sized
  const uint32_t bindings[] = {0, 1, 2, 3, 4, 5, 6, 7, 9};
  ASSERT_EQ(r.bindings.size(), expected.size());
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(r.bindings[i].binding, bindings[i]);
    EXPECT_EQ(r.bindings[i].type, expected[i].first) << "binding " << bindings[i];
    EXPECT_EQ(r.bindings[i].count, expected[i].second) << "binding " << bindings[i];
  }
  EXPECT_EQ(r.pushConstantBytes, 0u);
  EXPECT_EQ(r.localSize, (std::array<uint32_t, 3>{4, 2, 3}));
}

// The push-constant extent follows Offset, ArrayStride and MatrixStride: scalars, a vec3
// ending before the next member's 16-byte alignment, an array, a column- and a row-major
// matrix, a nested struct at the end.
TEST(SpirvReflect, PushConstantExtentFromOffsetsAndStrides) {
  EXPECT_EQ(reflectGlsl("layout(push_constant) uniform P { float a; uint b; vec3 c; }; void main() {}")
                .pushConstantBytes,
            28u);
  EXPECT_EQ(reflectGlsl("layout(push_constant) uniform P { vec4 a; float b[3]; }; void main() {}").pushConstantBytes,
            28u);
  EXPECT_EQ(reflectGlsl("layout(push_constant) uniform P { float a; mat4 m; }; void main() {}").pushConstantBytes,
            80u);
  EXPECT_EQ(reflectGlsl("layout(push_constant) uniform P { layout(row_major) mat2x3 m; }; void main() {}")
                .pushConstantBytes,
            24u);  // row major: 3 rows of 2 floats, 8 bytes apart (std430)
  EXPECT_EQ(reflectGlsl(R"(
    struct Inner { vec2 a; float b; };
    layout(push_constant) uniform P { uvec4 head; Inner inner; };
    void main() {})")
                .pushConstantBytes,
            28u);
}

TEST(SpirvReflect, LocalSizeFromSpecializationConstants) {
  const vk::SpirvReflection r =
      reflectGlsl("layout(local_size_x_id = 0, local_size_x = 32, local_size_y = 4) in; void main() {}");
  EXPECT_EQ(r.localSize, (std::array<uint32_t, 3>{32, 4, 1}));  // x: the specialization constant's default
}

TEST(SpirvReflect, MalformedWordsAreClearErrors) {
  const std::vector<uint32_t> good(std::begin(spv_test_fg_fill_comp), std::end(spv_test_fg_fill_comp));
  EXPECT_NO_THROW(vk::reflectSpirv(good));

  EXPECT_NE(errorOf({}).find("SPIR-V of broken shader: not SPIR-V: 0 words, fewer than the 5-word header"),
            std::string::npos)
      << errorOf({});
  EXPECT_NE(errorOf(std::span(good).first(3)).find("fewer than the 5-word header"), std::string::npos);

  std::vector<uint32_t> words = good;
  words[0] = 0x03022307;  // the magic in the other byte order
  EXPECT_NE(errorOf(words).find("bad magic number 0x03022307 (expected 0x07230203)"), std::string::npos)
      << errorOf(words);

  // Every instruction cut after its first word is reported, at its own position.
  for (size_t at = 5; at < good.size(); at += good[at] >> 16) {
    const size_t count = good[at] >> 16;
    if (count < 2) continue;
    const std::string e = errorOf(std::span(good).first(at + 1));
    EXPECT_NE(e.find("truncated instruction at word " + std::to_string(at) + ": " + std::to_string(count) +
                     " words, 1 left"),
              std::string::npos)
        << e;
  }

  words = good;
  words[5] = 0;  // an instruction of 0 words would never advance
  EXPECT_NE(errorOf(words).find("malformed instruction at word 5: a word count of 0"), std::string::npos)
      << errorOf(words);

  // An OpDecorate Binding without its literal: a 3-word instruction the reader must not overrun.
  words = {good.begin(), good.begin() + 5};
  words.insert(words.end(), {3u << 16 | kOpDecorate, 7, 33});
  EXPECT_NE(errorOf(words).find("opcode 71 needs 4 words, has 3"), std::string::npos) << errorOf(words);
}

TEST(SpirvReflect, UnsupportedLayoutsAreClearErrors) {
  std::string e;
  try {
    reflectGlsl("layout(set = 1, binding = 2) buffer B { float v[]; }; void main() { v[0] = 1; }");
  } catch (const Error& error) {
    e = error.what();
  }
  EXPECT_NE(e.find("SPIR-V of reflect test: binding 2 is in descriptor set 1; only set 0 is supported"),
            std::string::npos)
      << e;

  // A storage image whose Sampled operand says "known at run time only": no descriptor type.
  std::vector<uint32_t> words(std::begin(spv_test_fg_to_image_comp), std::end(spv_test_fg_to_image_comp));
  const long image = findInstruction(words, kOpTypeImage);
  ASSERT_GT(image, 0);
  words[size_t(image) + 7] = 0;
  EXPECT_NE(errorOf(words).find("binding 1 (variable %"), std::string::npos) << errorOf(words);
  EXPECT_NE(errorOf(words).find("cannot tell its descriptor type"), std::string::npos) << errorOf(words);

  // The same set decoration patched in the generated words (glslangValidator's output).
  words.assign(std::begin(spv_test_fg_fill_comp), std::end(spv_test_fg_fill_comp));
  const long set = findInstruction(words, kOpDecorate, 2, kDecorationDescriptorSet);
  ASSERT_GT(set, 0);
  words[size_t(set) + 3] = 3;
  EXPECT_NE(errorOf(words).find("binding 0 is in descriptor set 3"), std::string::npos) << errorOf(words);
}
