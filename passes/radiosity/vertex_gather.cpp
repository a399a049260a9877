#include "passes/radiosity/vertex_gather.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/error.h"
#include "engine/vk/context.h"
#include "gi_radiosity_comp.spv.h"
#include "gi_vertex_gather_comp.spv.h"
#include "passes/radiosity/buffers.h"

namespace bounce::passes {

VertexGather::VertexGather(const vk::Context& ctx, const bake::Bake& bake, const vk::BindingLimits& limits)
    : ctx_(ctx) {
  const bake::SparseMatrix& G = bake.vertexGather;
  const uint32_t vertices = uint32_t(bake.patches.vertexWeights.size()), rays = bake.params.vertexGather.rays;
  n_ = uint32_t(bake.patches.size());
  padded_ = gi::paddedRows(n_);
  if (G.rows != vertices || G.cols != n_ || G.rowStart.size() != size_t(vertices) + 1 ||
      G.column.size() != G.value.size() || G.rowStart.back() != G.value.size())
    throw Error("radiosity: the bake's vertex gather does not match its render vertices and patches");
  if (rays < bake::kMinVertexGatherRays || rays > bake::kMaxVertexGatherRays ||
      n_ > (1u << bake::kVertexGatherPatchBits))
    throw Error("radiosity: a vertex gather of " + std::to_string(rays) + " rays for " + std::to_string(n_) +
                " patches does not fit its 22-bit patch and 10-bit count entries");
  std::vector<uint32_t> entries(G.value.size());
  for (size_t k = 0; k < G.value.size(); ++k) {
    const uint32_t count = uint32_t(std::lround(double(G.value[k]) * rays));
    entries[k] = G.column[k] | (std::min(count, bake::kMaxVertexGatherRays) << bake::kVertexGatherPatchBits);
  }
  rows_ = SparseRows(ctx, G.rowStart, std::move(entries), 1, limits,
                     {"gi vertex gather rows", "gi vertex gather entries"});
  scale_ = 1.0f / float(rays);
  limits.requireTexelElements(padded_, "radiosity: the vertex gather's patch radiosity");
  radiosity_ = gi::zeroedBuffer(ctx, VkDeviceSize(padded_) * 16, "gi patch radiosity",
                                VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
  radiosityView_ = vk::BufferView(ctx, radiosity_.buffer, VK_FORMAT_R32G32B32A32_SFLOAT);
  radiosityPipe_ = vk::createComputePipeline(ctx, spv_gi_radiosity_comp, "gi radiosity");
  gatherPipe_ = vk::createComputePipeline(ctx, spv_gi_vertex_gather_comp, "gi vertex gather");
}

fg::BufferHandle VertexGather::addToGraph(fg::Graph& graph, fg::BufferHandle b0, fg::BufferHandle h,
                                          fg::BufferHandle patches, fg::BufferHandle vertexIndirect) {
  const VkDescriptorType S = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, T = VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
  struct Radiosity {
    fg::BufferHandle b0, h, patches, out;
  };
  const fg::BufferHandle radiosity = gi::import(graph, "gi patch radiosity", radiosity_);
  const auto& rad = graph.addPass<Radiosity>(
      "gi radiosity",
      [&](fg::PassBuilder& b, Radiosity& d) {
        d.b0 = b.read(b0, fg::Access::StorageReadCompute);
        d.h = b.read(h, fg::Access::StorageReadCompute);
        d.patches = b.read(patches, fg::Access::StorageReadCompute);
        d.out = b.write(radiosity, fg::Access::StorageWriteCompute);
      },
      [this](const Radiosity& d, fg::PassContext& pc) {
        vk::DescriptorWrites w;
        gi::storageBuffers(w, 0, {pc.buffer(d.b0), pc.buffer(d.h), pc.buffer(d.patches), pc.buffer(d.out)});
        gpu::GiPush push{};
        push.counts = glm::uvec4(n_, padded_, 0, 0);
        gi::dispatch(ctx_, pc.cmd, radiosityPipe_, w, push, gi::groups(padded_));
      });
  const fg::BufferHandle starts = rows_.importStarts(graph), entries = rows_.importEntries(graph);
  struct Gather {
    fg::BufferHandle starts, entries, b, out;
  };
  const auto& gather = graph.addPass<Gather>(
      "gi vertex gather",
      [&](fg::PassBuilder& b, Gather& d) {
        d.starts = b.read(starts, fg::Access::StorageReadCompute);
        d.entries = b.read(entries, fg::Access::TexelReadCompute);
        d.b = b.read(rad.out, fg::Access::TexelReadCompute);
        d.out = b.write(vertexIndirect, fg::Access::StorageWriteCompute);
      },
      [this, S, T](const Gather& d, fg::PassContext& pc) {
        for (size_t i = 0; i < rows_.chunks().size(); ++i) {
          const vk::UnitChunk& c = rows_.chunks()[i];
          // The entries and B through texel buffer views: the same buffers as d.entries, d.b.
          vk::DescriptorWrites w;
          w.buffer(0, S, pc.buffer(d.starts))
              .texelBuffer(1, T, rows_.view(i))
              .texelBuffer(2, T, radiosityView_.view)
              .buffer(3, S, pc.buffer(d.out));
          gpu::GiPush push{};
          push.counts = glm::uvec4(c.count, c.first, uint32_t(c.windows[0].firstElement), 0);
          push.scale = glm::vec4(scale_, 0, 0, 0);
          gi::dispatch(ctx_, pc.cmd, gatherPipe_, w, push, gi::groups(c.count));
        }
      });
  return gather.out;
}

}  // namespace bounce::passes
