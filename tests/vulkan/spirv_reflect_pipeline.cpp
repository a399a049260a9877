// Pipelines whose layout comes from SPIR-V reflection (vk::createComputePipeline(ctx, spirv,
// name)) under the validation layer: every compute shader of the product, and the frame graph's
// fill shader run end to end with its reflected push-constant range.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "engine/error.h"
#include "engine/vk/glsl_compiler.h"
#include "engine/vk/pipeline.h"
#include "engine/vk/resources.h"
#include "tests/support/vulkan_test.h"

#include "forward_frag.spv.h"
#include "gi_bounce_comp.spv.h"
#include "gi_local_emission_comp.spv.h"
#include "gi_local_far_clusters_comp.spv.h"
#include "gi_local_far_irradiance_comp.spv.h"
#include "gi_local_gather_comp.spv.h"
#include "gi_local_gather_half_comp.spv.h"
#include "gi_local_irradiance_comp.spv.h"
#include "gi_bounce_sparse_comp.spv.h"
#include "gi_first_bounce_comp.spv.h"
#include "gi_gather_comp.spv.h"
#include "gi_gather_dense_comp.spv.h"
#include "gi_gather_wide_comp.spv.h"
#include "gi_inject_comp.spv.h"
#include "gi_radiosity_comp.spv.h"
#include "gi_spread_comp.spv.h"
#include "gi_spread_wide_comp.spv.h"
#include "gi_temporal_comp.spv.h"
#include "gi_temporal_prep_comp.spv.h"
#include "gi_vertex_gather_comp.spv.h"
#include "test_fg_fill_comp.spv.h"

using namespace bounce;

class ReflectedPipelineTest : public test::VulkanTest {};

TEST_F(ReflectedPipelineTest, EveryProductComputeShaderPassesValidation) {
  const std::vector<std::pair<const char*, std::span<const uint32_t>>> shaders = {
      {"gi gather", spv_gi_gather_comp},
      {"gi gather wide", spv_gi_gather_wide_comp},
      {"gi gather dense", spv_gi_gather_dense_comp},
      {"gi bounce sparse", spv_gi_bounce_sparse_comp},
      {"gi bounce", spv_gi_bounce_comp},
      {"gi first bounce", spv_gi_first_bounce_comp},
      {"gi inject", spv_gi_inject_comp},
      {"gi spread", spv_gi_spread_comp},
      {"gi spread wide", spv_gi_spread_wide_comp},
      {"gi radiosity", spv_gi_radiosity_comp},
      {"gi vertex gather", spv_gi_vertex_gather_comp},
      {"gi temporal prep", spv_gi_temporal_prep_comp},
      {"gi temporal", spv_gi_temporal_comp},
      {"gi local emission", spv_gi_local_emission_comp},
      {"gi local gather", spv_gi_local_gather_comp},
      {"gi local irradiance", spv_gi_local_irradiance_comp},
      {"gi local far clusters", spv_gi_local_far_clusters_comp},
      {"gi local far irradiance", spv_gi_local_far_irradiance_comp},
      {"gi local gather half", spv_gi_local_gather_half_comp},
  };
  for (const auto& [name, spirv] : shaders) {
    const vk::Pipeline p = vk::createComputePipeline(ctx(), spirv, name);
    EXPECT_NE(p.pipeline, VK_NULL_HANDLE) << name;
    EXPECT_EQ(p.bindPoint, VK_PIPELINE_BIND_POINT_COMPUTE) << name;
  }
}

// v[i] = i * scale + offset through the reflected layout: one storage buffer, 12 bytes of push
// constants.
TEST_F(ReflectedPipelineTest, FillShaderRunsWithItsReflectedLayout) {
  const vk::Pipeline fill = vk::createComputePipeline(ctx(), spv_test_fg_fill_comp, "fill");
  constexpr uint32_t kCount = 100;
  vk::Buffer out(ctx(), kCount * sizeof(float), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::HostVisible,
                 "fill out");
  struct {
    float scale, offset;
    uint32_t count;
  } push{0.5f, 3.0f, kCount};
  static_assert(sizeof(push) == 12);
  ctx().submitAndWait([&](VkCommandBuffer cmd) {
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, fill.pipeline);
    vk::DescriptorWrites().buffer(0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, out.buffer).push(ctx(), cmd, fill);
    vkCmdPushConstants(cmd, fill.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(push), &push);
    vkCmdDispatch(cmd, (kCount + 63) / 64, 1, 1);
  });
  std::vector<float> v(kCount);
  out.download(v.data(), v.size() * sizeof(float));
  for (uint32_t i = 0; i < kCount; ++i) EXPECT_EQ(v[i], float(i) * 0.5f + 3.0f) << i;
}

TEST_F(ReflectedPipelineTest, NonComputeShaderIsAClearError) {
  try {
    vk::createComputePipeline(ctx(), spv_forward_frag, "forward");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "SPIR-V of forward: not a compute shader");
  }
}

TEST_F(ReflectedPipelineTest, RuntimeSizedDescriptorArrayNeedsAnExplicitCount) {
  const std::vector<uint32_t> spirv = vk::compileGlsl(R"(#version 450
    #extension GL_EXT_nonuniform_qualifier : require
    layout(local_size_x = 1) in;
    layout(set = 0, binding = 3) buffer B { float v; } many[];
    void main() { many[nonuniformEXT(0)].v = 1.0; })",
                                                      VK_SHADER_STAGE_COMPUTE_BIT, "runtime array");
  try {
    vk::createComputePipeline(ctx(), spirv, "runtime array");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("SPIR-V of runtime array: binding 3 is a runtime-sized array"),
              std::string::npos)
        << e.what();
  }
}
