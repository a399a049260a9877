#include "passes/radiosity/matrix_gather.h"

#include <algorithm>
#include <cstring>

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
  if (const std::string problem = bake::validate(m); !problem.empty())
    throw Error("radiosity: the bake's compressed matrix: " + problem);
  if (m.n != n_) throw Error("radiosity: the bake's compressed matrix does not match its patches");
  blockSize_ = m.blockSize;
  if (blockSize_ == 0 || blockSize_ % kGatherRows != 0)
    throw Error("radiosity: block size " + std::to_string(blockSize_) + " of the compressed matrix is not a multiple of " +
                std::to_string(kGatherRows));
  globalScale_ = m.globalScale;
  blockRowStart_ = gi::uploadBuffer(ctx, m.blockRowStart, "gi matrix block rows");
  blockColumn_ = gi::uploadBuffer(ctx, m.blockColumn, "gi matrix block columns");
  blockData_ = gi::uploadBuffer(ctx, bake::gpuBlockWords(m), "gi matrix blocks", VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
  rowColour_ = gi::uploadBuffer(ctx, m.rowColour, "gi matrix row colours");
  // Padded like B0: the last block's padding columns read factor 0.
  inputRows_ = std::max(padded_, m.blockRows * m.blockSize);
  std::vector<float> columns(size_t(inputRows_) * 4, 0.0f);
  std::copy(m.columnColour.begin(), m.columnColour.end(), columns.begin());
  columnColour_ = gi::uploadBuffer(ctx, columns, "gi matrix column colours");
  // x: a uniform buffer where it fits, else read through a texel buffer.
  x_ = gi::rowVectorBuffer(ctx, inputRows_, uniformX_, "gi scaled primary radiosity",
                           VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
  if (!uniformX_) {
    limits.requireTexelElements(inputRows_, "radiosity: the gather's input vector");
    xView_ = vk::BufferView(ctx, x_.buffer, VK_FORMAT_R32G32B32A32_SFLOAT);
  }
  // Chunks of whole block rows whose data fits one texel view of uvec4.
  const VkDeviceSize blockBytes = VkDeviceSize(bake::gpuWordsPerBlock(m.blockSize)) * 4;
  for (const vk::UnitChunk& c :
       vk::chunkUnits(m.blockRows,
                      {vk::texelLayout(limits, 16, [&](uint32_t br) { return m.blockRowStart[br] * blockBytes; })},
                      "radiosity: a block row of the matrix")) {
    Chunk chunk;
    chunk.firstRow = c.first * blockSize_;
    chunk.rows = std::min((c.first + c.count) * blockSize_, n_) - chunk.firstRow;
    chunk.window = c.windows[0];
    chunks_.push_back(chunk);
    dataViews_.emplace_back(ctx, blockData_.buffer, VK_FORMAT_R32G32B32A32_UINT, chunk.window.offset,
                            std::min<VkDeviceSize>(chunk.window.range, blockData_.size - chunk.window.offset));
  }
  pipeline_ = vk::createComputePipeline(
      ctx, uniformX_ ? std::span<const uint32_t>(spv_gi_gather_comp) : std::span<const uint32_t>(spv_gi_gather_wide_comp),
      "gi gather");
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
  // Storage bindings of whole groups of 64 rows (rows of padded_ floats: offsets stay aligned).
  const VkDeviceSize rowBytes = VkDeviceSize(padded_) * 4;
  const uint32_t groupsOfRows = (n_ + gi::kGroup - 1) / gi::kGroup;
  for (const vk::UnitChunk& c : vk::chunkUnits(
           groupsOfRows,
           {vk::storageLayout(limits, 16, [&](uint32_t g) { return std::min(g * gi::kGroup, n_) * rowBytes; })},
           "radiosity: a row of the dense matrix")) {
    Chunk chunk;
    chunk.firstRow = c.first * gi::kGroup;
    chunk.rows = std::min((c.first + c.count) * gi::kGroup, n_) - chunk.firstRow;
    chunk.window = c.windows[0];
    chunks_.push_back(chunk);
  }
  pipeline_ = vk::createComputePipeline(ctx, spv_gi_gather_dense_comp, "gi gather dense");
}

fg::BufferHandle MatrixGather::importColumnColours(fg::Graph& graph) const {
  return graph.importBuffer("gi matrix column colours", columnColour_.buffer, {columnColour_.size});
}

fg::BufferHandle MatrixGather::importInput(fg::Graph& graph) const {
  return graph.importBuffer("gi scaled primary radiosity", x_.buffer, {x_.size});
}

VkDeviceSize MatrixGather::bytes() const {
  return gi::bytesOf({&blockRowStart_, &blockColumn_, &blockData_, &rowColour_, &columnColour_, &x_, &dense_[0],
                      &dense_[1], &dense_[2]});
}

fg::BufferHandle MatrixGather::addToGraph(fg::Graph& graph, fg::BufferHandle input, fg::BufferHandle h) {
  struct Gather {
    fg::BufferHandle m[3], colour, x, h;
  };
  auto import = [&](const char* name, const vk::Buffer& b) { return graph.importBuffer(name, b.buffer, {b.size}); };
  fg::BufferHandle m[3], colour;
  if (compressed_) {
    m[0] = import("gi matrix block rows", blockRowStart_);
    m[1] = import("gi matrix block columns", blockColumn_);
    m[2] = import("gi matrix blocks", blockData_);
    colour = import("gi matrix row colours", rowColour_);
  } else {
    m[0] = import("gi matrix r", dense_[0]);
    m[1] = import("gi matrix g", dense_[1]);
    m[2] = import("gi matrix b", dense_[2]);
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
          const Chunk& c = chunks_[i];
          vk::DescriptorWrites w;
          gpu::GiPush push{};
          if (compressed_) {
            w.buffer(0, S, pc.buffer(d.m[0])).buffer(1, S, pc.buffer(d.m[1])).texelBuffer(2, T, dataViews_[i].view);
            if (uniformX_) w.buffer(3, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, pc.buffer(d.x));
            else w.texelBuffer(3, T, xView_.view);  // d.x's buffer
            w.buffer(5, S, pc.buffer(d.colour));
            push.counts = glm::uvec4(n_, blockSize_, c.firstRow, uint32_t(c.window.firstElement));
          } else {
            for (uint32_t k = 0; k < 3; ++k) w.buffer(k, S, pc.buffer(d.m[k]), c.window.offset, c.window.range);
            w.buffer(3, S, pc.buffer(d.x));
            push.counts = glm::uvec4(n_, padded_, c.firstRow, 0);
          }
          w.buffer(4, S, pc.buffer(d.h));
          push.scale = glm::vec4(globalScale_, 0, 0, 0);
          const uint32_t invocations = (c.rows + blockSize_ - 1) / blockSize_ * (blockSize_ / kGatherRows);
          gi::dispatch(ctx_, pc.cmd, pipeline_, w, push,
                       compressed_ ? (invocations + kGatherGroup - 1) / kGatherGroup : gi::groups(c.rows));
        }
      });
  return gather.h;
}

}  // namespace bounce::passes
