// The display transform's GLSL, compiled at run time and dispatched as a compute shader,
// matches DisplayTransform::applyCpu for every view and several exposures. Binds the
// exposure block at the contract's default place (set 0, binding 8, push descriptors), the
// way a display pass would.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "engine/colour/display_transform.h"
#include "engine/colour/ocio_config.h"
#include "engine/vk/context.h"
#include "engine/vk/glsl_compiler.h"
#include "engine/vk/pipeline.h"
#include "engine/vk/resources.h"
#include "tests/support/vulkan_test.h"

using namespace bounce;

namespace {

// Ramp 0..1, HDR values, saturated colours, negatives, and varied alpha.
std::vector<float> testColours() {
  std::vector<float> px;
  for (int i = 0; i <= 256; ++i) {
    float v = float(i) / 256.0f;
    px.insert(px.end(), {v, v * v, 1.0f - v, v});
  }
  for (float v : {1.0f, 1.5f, 2.0f, 4.0f, 10.0f, 37.5f, 100.0f, 1000.0f})
    px.insert(px.end(), {v, 0.5f * v, 0.1f * v, 1.0f});
  for (float v : {0.0031f, 0.00304f, 0.0031308f, 1e-5f, 0.18f})  // around the curve's break
    px.insert(px.end(), {v, v, v, 0.25f});
  px.insert(px.end(), {-0.5f, 0.2f, 0.3f, 0.0f});
  px.insert(px.end(), {0.9f, -0.01f, 2.0f, 1.0f});
  return px;
}

std::string computeShader(const std::string& displayGlsl) {
  return "#version 450\n"
         "layout(local_size_x = 64) in;\n"
         "layout(set = 0, binding = 0, std430) readonly buffer In { vec4 inColours[]; };\n"
         "layout(set = 0, binding = 1, std430) writeonly buffer Out { vec4 outColours[]; };\n"
         "layout(push_constant) uniform Push { uint count; } push;\n" +
         displayGlsl +
         "void main() {\n"
         "  uint i = gl_GlobalInvocationID.x;\n"
         "  if (i < push.count) outColours[i] = bounceDisplay(inColours[i]);\n"
         "}\n";
}

}  // namespace

class ColourGpu : public test::VulkanTest {};

TEST_F(ColourGpu, GlslMatchesCpuForEveryViewAndExposure) {
  const std::vector<float> input = testColours();
  const uint32_t count = uint32_t(input.size() / 4);
  const VkDeviceSize bytes = input.size() * sizeof(float);

  vk::Buffer in(ctx(), bytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::HostVisible, "colours in");
  vk::Buffer out(ctx(), bytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::HostVisible, "colours out");
  vk::Buffer params(ctx(), sizeof(colour::DisplayParams), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT,
                    vk::MemoryUse::HostVisible, "display params");
  in.upload(input.data(), bytes);

  const colour::GlslOptions contract;  // the defaults a display pass relies on
  const std::vector<vk::Binding> bindings = {
      {0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_SHADER_STAGE_COMPUTE_BIT},
      {1, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, VK_SHADER_STAGE_COMPUTE_BIT},
      {contract.binding, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, VK_SHADER_STAGE_COMPUTE_BIT},
  };
  ASSERT_EQ(contract.set, 0u);  // bounce pipelines have one push-descriptor set

  for (const std::string& view : colour::displayViews()) {
    colour::DisplayTransform transform(view);
    const std::vector<uint32_t> spirv = vk::compileGlsl(
        computeShader(transform.glslFunction()), VK_SHADER_STAGE_COMPUTE_BIT, "colour_gpu_" + view);
    vk::Pipeline pipeline = vk::createComputePipeline(ctx(), spirv, bindings, sizeof(uint32_t),
                                                      ("colour_gpu_" + view).c_str());

    for (float ev : {0.0f, 1.0f, -2.5f, 3.0f}) {
      const colour::DisplayParams p = colour::displayParams(ev);
      params.upload(&p, sizeof(p));
      std::vector<float> zeros(input.size(), -7.0f);  // stale output must not pass
      out.upload(zeros.data(), bytes);

      ctx().submitAndWait([&](VkCommandBuffer cmd) {
        vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline.pipeline);
        vk::DescriptorWrites()
            .buffer(0, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, in.buffer)
            .buffer(1, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, out.buffer)
            .buffer(contract.binding, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, params.buffer)
            .push(ctx(), cmd, pipeline);
        vkCmdPushConstants(cmd, pipeline.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(count), &count);
        vkCmdDispatch(cmd, (count + 63) / 64, 1, 1);
        // Make the shader writes visible to the host read after the wait.
        VkMemoryBarrier barrier{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
        barrier.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
        barrier.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
        vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1,
                             &barrier, 0, nullptr, 0, nullptr);
      });

      std::vector<float> gpu(input.size());
      out.download(gpu.data(), bytes);
      std::vector<float> cpu = input;
      transform.applyCpu(cpu.data(), count, ev);

      float maxError = 0.0f;
      for (size_t i = 0; i < cpu.size(); ++i) {
        // Relative for the Raw view's large values, absolute for encoded ones. lavapipe
        // measured <= 6e-7; 2e-5 leaves room for GPUs with approximate pow/log.
        const float error = std::abs(gpu[i] - cpu[i]) / std::max(1.0f, std::abs(cpu[i]));
        EXPECT_LE(error, 2e-5f) << view << " EV " << ev << " pixel " << i / 4 << " channel " << i % 4
                                << ": gpu " << gpu[i] << " cpu " << cpu[i] << " in " << input[i];
        maxError = std::max(maxError, error);
      }
      RecordProperty(view + "_ev" + std::to_string(int(ev * 10)) + "_max_error", std::to_string(maxError));
      std::printf("view %-8s EV %+4.1f: max |gpu - cpu| = %.3g over %u colours\n", view.c_str(), ev,
                  maxError, count);
    }
  }
}
