#include "passes/radiosity/iterative_bounces.h"

#include <string>

#include "engine/bake/transport.h"
#include "engine/error.h"
#include "engine/vk/context.h"
#include "gi_bounce_comp.spv.h"
#include "gi_bounce_sparse_comp.spv.h"
#include "passes/radiosity/buffers.h"

namespace bounce::passes {

IterativeBounces::IterativeBounces(const vk::Context& ctx, const bake::SparseMatrix& F, uint32_t patches, int bounces,
                                   bool sparse, const vk::Buffer& b0, const vk::BindingLimits& limits)
    : ctx_(ctx), bounces_(bounces), sparse_(sparse) {
  if (bounces < 1 || bounces > bake::kMaxBounces)
    throw Error("radiosity: iterative bounces " + std::to_string(bounces) + " outside 1..16");
  n_ = patches;
  padded_ = gi::paddedRows(n_);
  if (F.rows != n_ || F.rowStart.size() != size_t(n_) + 1)
    throw Error("radiosity: the bake's form factors do not match its patches");
  limits.requireTexelElements(padded_, "radiosity: the iterative gather's vectors");
  if (sparse_) {
    sparseF_ = SparseRows::formFactors(ctx, F, n_, n_, limits, {"gi form factor rows", "gi form factors"});
    pipeline_ = vk::createComputePipeline(ctx, spv_gi_bounce_sparse_comp, "gi bounce");
  } else {
    std::vector<float> rows(size_t(n_) * padded_, 0.0f);
    for (uint32_t i = 0; i < n_; ++i)
      for (uint64_t k = F.rowStart[i]; k < F.rowStart[i + 1]; ++k) rows[size_t(i) * padded_ + F.column[k]] = F.value[k];
    // F through texel views of RGBA32F (4 entries a texel), one per chunk of whole 64-row groups.
    denseF_ = gi::uploadBuffer(ctx, rows, "gi form factors", VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
    denseChunks_ =
        gi::rowGroupChunks(n_, VkDeviceSize(padded_) * 4, limits, true, "radiosity: a row of the form factors");
    for (const vk::UnitChunk& c : denseChunks_)
      denseViews_.emplace_back(ctx, denseF_.buffer, VK_FORMAT_R32G32B32A32_SFLOAT, c.windows[0].offset,
                               c.windows[0].range);
    pipeline_ = vk::createComputePipeline(ctx, spv_gi_bounce_comp, "gi bounce");
  }
  for (int k = 0; k < 2; ++k) {
    ping_[k] = gi::zeroedBuffer(ctx, VkDeviceSize(padded_) * 16, k ? "gi bounce b" : "gi bounce a",
                                VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
    pingViews_[k] = vk::BufferView(ctx, ping_[k].buffer, VK_FORMAT_R32G32B32A32_SFLOAT);
  }
  b0View_ = vk::BufferView(ctx, b0.buffer, VK_FORMAT_R32G32B32A32_SFLOAT);
}

VkDeviceSize IterativeBounces::bytes() const {
  return sparseF_.bytes() + gi::bytesOf({&denseF_, &ping_[0], &ping_[1]});
}

fg::BufferHandle IterativeBounces::addToGraph(fg::Graph& graph, fg::BufferHandle patches, fg::BufferHandle b0,
                                              fg::BufferHandle h) {
  const fg::BufferHandle F = sparse_ ? sparseF_.importEntries(graph) : gi::import(graph, "gi form factors", denseF_);
  const fg::BufferHandle starts = sparse_ ? sparseF_.importStarts(graph) : fg::BufferHandle{};
  fg::BufferHandle ping[2] = {gi::import(graph, "gi bounce a", ping_[0]), gi::import(graph, "gi bounce b", ping_[1])};
  fg::BufferHandle in = b0;
  for (int k = 0; k < bounces_; ++k) {
    struct Bounce {
      fg::BufferHandle f, starts, in, b0, patches, out, h;
    };
    fg::BufferHandle& out = ping[k & 1];
    const auto& pass = graph.addPass<Bounce>(
        "gi bounce " + std::to_string(k + 1),
        [&](fg::PassBuilder& b, Bounce& d) {
          d.f = b.read(F, fg::Access::TexelReadCompute);
          if (sparse_) d.starts = b.read(starts, fg::Access::StorageReadCompute);
          d.b0 = b.read(b0, fg::Access::TexelReadCompute);
          d.in = k == 0 ? d.b0 : b.read(in, fg::Access::TexelReadCompute);  // bounce 1 starts from B0
          d.patches = b.read(patches, fg::Access::StorageReadCompute);
          d.out = b.write(out, fg::Access::StorageWriteCompute);
          d.h = b.write(h, fg::Access::StorageWriteCompute);
        },
        [this, k](const Bounce& d, fg::PassContext& pc) {
          const VkDescriptorType S = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, T = VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
          // Views of d.f (per chunk), d.in (B0 or the other ping buffer) and d.b0; the sparse F
          // also binds its row starts first.
          const VkBufferView in = k == 0 ? b0View_.view : pingViews_[(k - 1) & 1].view;
          const uint32_t first = sparse_ ? 1 : 0;
          const std::vector<vk::UnitChunk>& chunks = sparse_ ? sparseF_.chunks() : denseChunks_;
          for (size_t i = 0; i < chunks.size(); ++i) {
            const vk::UnitChunk& c = chunks[i];
            vk::DescriptorWrites writes;
            if (sparse_) writes.buffer(0, S, pc.buffer(d.starts));
            writes.texelBuffer(first, T, sparse_ ? sparseF_.view(i) : denseViews_[i].view)
                .texelBuffer(first + 1, T, in)
                .texelBuffer(first + 2, T, b0View_.view);
            gi::storageBuffers(writes, first + 3, {pc.buffer(d.patches), pc.buffer(d.out), pc.buffer(d.h)});
            gpu::GiPush push{};
            const gi::RowRange rows = gi::chunkRows(c, sparse_ ? 1 : gi::kGroup, n_);
            push.counts = sparse_ ? glm::uvec4(rows.count, rows.first, uint32_t(c.windows[0].firstElement), 0)
                                  : glm::uvec4(n_, padded_, rows.first, 0);
            gi::dispatch(ctx_, pc.cmd, pipeline_, writes, push, gi::groups(rows.count));
          }
        });
    out = pass.out;
    h = pass.h;
    in = out;
  }
  return h;
}

}  // namespace bounce::passes
