#include "passes/radiosity/spread.h"

#include <span>
#include <string>

#include "engine/error.h"
#include "engine/vk/context.h"
#include "gi_spread_comp.spv.h"
#include "gi_spread_wide_comp.spv.h"
#include "passes/radiosity/buffers.h"

namespace bounce::passes {

SpreadPass::SpreadPass(const vk::Context& ctx, const bake::PatchSet& ps, bool hUniform)
    : ctx_(ctx), hUniform_(hUniform) {
  const uint32_t n = uint32_t(ps.size());
  vertices_ = uint32_t(ps.vertexWeights.size());
  std::vector<gpu::GiVertexWeights> weights(vertices_);
  for (uint32_t v = 0; v < vertices_; ++v) {
    const bake::VertexPatchWeights& w = ps.vertexWeights[v];
    for (int k = 0; k < 4; ++k) {
      if (w.patch[k] >= n)
        throw Error("radiosity: vertex " + std::to_string(v) + " names patch " + std::to_string(w.patch[k]) + " of " +
                    std::to_string(n));
      weights[v].patches[k] = w.patch[k];
      weights[v].weights[k] = w.weight[k];
    }
  }
  weights_ = gi::uploadBuffer(ctx, weights, "gi vertex weights");
  const std::span<const uint32_t> spirv = hUniform_ ? std::span<const uint32_t>(spv_gi_spread_comp)
                                                    : std::span<const uint32_t>(spv_gi_spread_wide_comp);
  pipeline_ = vk::createComputePipeline(ctx, spirv, "gi spread");
}

fg::BufferHandle SpreadPass::addToGraph(fg::Graph& graph, fg::BufferHandle h, fg::BufferHandle vertexIndirect) {
  const fg::BufferHandle weights = gi::import(graph, "gi vertex weights", weights_);
  struct Spread {
    fg::BufferHandle weights, h, out;
  };
  const auto& spread = graph.addPass<Spread>(
      "gi spread",
      [&](fg::PassBuilder& b, Spread& d) {
        d.weights = b.read(weights, fg::Access::StorageReadCompute);
        d.h = b.read(h, hUniform_ ? fg::Access::UniformBuffer : fg::Access::StorageReadCompute);
        d.out = b.write(vertexIndirect, fg::Access::StorageWriteCompute);
      },
      [this](const Spread& d, fg::PassContext& pc) {
        const VkDescriptorType S = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
        vk::DescriptorWrites w;
        w.buffer(0, S, pc.buffer(d.weights))
            .buffer(1, hUniform_ ? VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER : S, pc.buffer(d.h))
            .buffer(2, S, pc.buffer(d.out));
        gpu::GiPush push{};
        push.counts = glm::uvec4(vertices_, 0, 0, 0);
        gi::dispatch(ctx_, pc.cmd, pipeline_, w, push, gi::groups(vertices_));
      });
  return spread.out;
}

}  // namespace bounce::passes
