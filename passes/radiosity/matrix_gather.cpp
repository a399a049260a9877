#include "passes/radiosity/matrix_gather.h"

#include <algorithm>
#include <cstring>
#include <span>

#include "engine/error.h"
#include "engine/vk/context.h"
#include "gi_gather_comp.spv.h"
#include "gi_gather_dense_comp.spv.h"
#include "gi_gather_wide_comp.spv.h"
#include "passes/radiosity/buffers.h"

namespace bounce::passes {
namespace {

// gi_gather.glsl: rows per invocation (block sizes are multiples) and invocations per workgroup.
constexpr uint32_t kGatherRows = 8, kGatherGroup = 16;

}  // namespace

MatrixGather::MatrixGather(const vk::Context& ctx, const bake::Bake& bake, const vk::BindingLimits& limits)
    : ctx_(ctx) {
  n_ = uint32_t(bake.patches.size());
  padded_ = gi::paddedRows(n_);
  compressed_ = bake.params.compression != bake::Compression::None;
  if (compressed_)
    createCompressed(ctx, bake.matrix, limits);
  else
    createDense(ctx, bake.dense, limits);
}

void MatrixGather::createCompressed(const vk::Context& ctx, const bake::CompressedMatrix& m,
                                    const vk::BindingLimits& limits) {
  if (m.n != n_) throw Error("radiosity: the bake's compressed matrix does not match its patches");
  // Padded like B0: the last block's padding columns read factor 0.
  inputRows_ = std::max(padded_, m.blockRows * m.blockSize);
  blocks_.emplace(ctx, m, inputRows_, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, "gi matrix",
                  "radiosity: the bake's compressed matrix");
  blockSize_ = unitRows_ = m.blockSize;  // 8 or 16 (validated): a multiple of kGatherRows
  globalScale_ = m.globalScale;
  // x: a uniform buffer where it fits, else read through a texel buffer.
  x_ = gi::rowVectorBuffer(ctx, inputRows_, uniformX_, "gi scaled primary radiosity",
                           VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
  if (!uniformX_) {
    limits.requireTexelElements(inputRows_, "radiosity: the gather's input vector");
    xView_ = vk::BufferView(ctx, x_.buffer, VK_FORMAT_R32G32B32A32_SFLOAT);
  }
  // Chunks of whole block rows whose data fits one texel view of uvec4.
  const VkDeviceSize blockBytes = VkDeviceSize(bake::gpuWordsPerBlock(m.blockSize)) * 4;
  chunks_ = vk::chunkUnits(
      m.blockRows, {vk::texelLayout(limits, 16, [&](uint32_t br) { return m.blockRowStart[br] * blockBytes; })},
      "radiosity: a block row of the matrix");
  const vk::Buffer& data = blocks_->data;
  for (const vk::UnitChunk& c : chunks_)
    dataViews_.emplace_back(ctx, data.buffer, VK_FORMAT_R32G32B32A32_UINT, c.windows[0].offset,
                            std::min<VkDeviceSize>(c.windows[0].range, data.size - c.windows[0].offset));
  const std::span<const uint32_t> spirv = uniformX_ ? std::span<const uint32_t>(spv_gi_gather_comp)
                                                    : std::span<const uint32_t>(spv_gi_gather_wide_comp);
  pipeline_ = vk::createComputePipeline(ctx, spirv, "gi gather");
}

void MatrixGather::createDense(const vk::Context& ctx, const bake::DenseRGB& m, const vk::BindingLimits& limits) {
  if (m.n != n_) throw Error("radiosity: the bake's matrix does not match its patches");
  inputRows_ = padded_;
  for (int c = 0; c < 3; ++c) {
    std::vector<float> rows(size_t(n_) * padded_, 0.0f);
    for (uint32_t i = 0; i < n_; ++i)
      std::memcpy(&rows[size_t(i) * padded_], &m.channel[c][size_t(i) * n_], n_ * sizeof(float));
    dense_[c] = gi::uploadBuffer(ctx, rows, c == 0 ? "gi matrix r" : c == 1 ? "gi matrix g" : "gi matrix b");
  }
  unitRows_ = gi::kGroup;
  chunks_ = gi::rowGroupChunks(n_, VkDeviceSize(padded_) * 4, limits, false, "radiosity: a row of the dense matrix");
  pipeline_ = vk::createComputePipeline(ctx, spv_gi_gather_dense_comp, "gi gather dense");
}

fg::BufferHandle MatrixGather::importColumnColours(fg::Graph& graph) const {
  return gi::import(graph, "gi matrix column colours", blocks_->columnColour);
}

fg::BufferHandle MatrixGather::importInput(fg::Graph& graph) const {
  return gi::import(graph, "gi scaled primary radiosity", x_);
}

VkDeviceSize MatrixGather::bytes() const {
  return (blocks_ ? blocks_->bytes() : 0) + gi::bytesOf({&x_, &dense_[0], &dense_[1], &dense_[2]});
}

fg::BufferHandle MatrixGather::addToGraph(fg::Graph& graph, fg::BufferHandle input, fg::BufferHandle h) {
  struct Gather {
    fg::BufferHandle m[3], colour, x, h;
  };
  fg::BufferHandle m[3], colour;
  if (compressed_) {
    m[0] = gi::import(graph, "gi matrix block rows", blocks_->rowStart);
    m[1] = gi::import(graph, "gi matrix block columns", blocks_->column);
    m[2] = gi::import(graph, "gi matrix blocks", blocks_->data);
    colour = gi::import(graph, "gi matrix row colours", blocks_->rowColour);
  } else {
    m[0] = gi::import(graph, "gi matrix r", dense_[0]);
    m[1] = gi::import(graph, "gi matrix g", dense_[1]);
    m[2] = gi::import(graph, "gi matrix b", dense_[2]);
  }
  const auto& gather = graph.addPass<Gather>(
      "gi gather",
      [&](fg::PassBuilder& b, Gather& d) {
        for (int c = 0; c < 3; ++c)
          d.m[c] = b.read(m[c], compressed_ && c == 2 ? fg::Access::TexelReadCompute : fg::Access::StorageReadCompute);
        d.x = b.read(input, !compressed_ ? fg::Access::StorageReadCompute
                            : uniformX_  ? fg::Access::UniformBuffer
                                         : fg::Access::TexelReadCompute);
        if (compressed_) d.colour = b.read(colour, fg::Access::StorageReadCompute);
        d.h = b.write(h, fg::Access::StorageWriteCompute);
      },
      [this](const Gather& d, fg::PassContext& pc) {
        const VkDescriptorType S = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, T = VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
        for (size_t i = 0; i < chunks_.size(); ++i) {
          const vk::BindingWindow& window = chunks_[i].windows[0];
          const gi::RowRange rows = gi::chunkRows(chunks_[i], unitRows_, n_);
          vk::DescriptorWrites w;
          gpu::GiPush push{};
          uint32_t groups = 0;
          if (compressed_) {
            w.buffer(0, S, pc.buffer(d.m[0])).buffer(1, S, pc.buffer(d.m[1])).texelBuffer(2, T, dataViews_[i].view);
            if (uniformX_) w.buffer(3, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, pc.buffer(d.x));
            else w.texelBuffer(3, T, xView_.view);  // d.x's buffer
            w.buffer(5, S, pc.buffer(d.colour));
            push.counts = glm::uvec4(n_, blockSize_, rows.first, uint32_t(window.firstElement));
            // kGatherRows rows of one block row per invocation.
            const uint32_t invocations = (rows.count + blockSize_ - 1) / blockSize_ * (blockSize_ / kGatherRows);
            groups = (invocations + kGatherGroup - 1) / kGatherGroup;
          } else {
            for (uint32_t k = 0; k < 3; ++k) w.buffer(k, S, pc.buffer(d.m[k]), window.offset, window.range);
            w.buffer(3, S, pc.buffer(d.x));
            push.counts = glm::uvec4(n_, padded_, rows.first, 0);
            groups = gi::groups(rows.count);
          }
          w.buffer(4, S, pc.buffer(d.h));
          push.scale = glm::vec4(globalScale_, 0, 0, 0);
          gi::dispatch(ctx_, pc.cmd, pipeline_, w, push, groups);
        }
      });
  return gather.h;
}

}  // namespace bounce::passes
