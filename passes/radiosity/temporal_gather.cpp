#include "passes/radiosity/temporal_gather.h"

#include <algorithm>
#include <string>

#include "engine/error.h"
#include "engine/vk/context.h"
#include "gi_temporal_comp.spv.h"
#include "gi_temporal_prep_comp.spv.h"
#include "passes/radiosity/buffers.h"

namespace bounce::passes {

TemporalGather::TemporalGather(const vk::Context& ctx, const bake::CompressedMatrix& m,
                               const bake::RowAliasTables& tables, const bake::TemporalOptions& options,
                               VkDeviceSize maxBindingBytes)
    : ctx_(ctx), options_(options) {
  bake::checkTemporalOptions(options);
  if (std::string problem = bake::checkRowAliasTables(tables, m); !problem.empty())
    throw Error("temporal GI: " + problem);
  n_ = m.n;
  blockSize_ = m.blockSize;
  globalScale_ = m.globalScale;
  padded_ = std::max(gi::paddedRows(n_), m.blockRows * m.blockSize);
  blocks_ = std::make_unique<GpuBlockMatrix>(ctx, m, padded_, 0, "gi temporal", "temporal GI: the compressed matrix");
  rowWeight_ = gi::uploadBuffer(ctx, tables.rowWeight, "gi temporal row weights");
  tables_ = gi::uploadBuffer(ctx, tables.entries, "gi temporal alias tables");
  gathered_ = gi::zeroedBuffer(ctx, VkDeviceSize(padded_) * 16, "gi temporal y");

  // Chunks of whole block rows whose block data (words) and alias entries (uvec2) each fit one
  // storage binding.
  const vk::BindingLimits limits = vk::bindingLimits(ctx, maxBindingBytes);
  const VkDeviceSize blockBytes = VkDeviceSize(bake::gpuWordsPerBlock(m.blockSize)) * 4;
  const uint32_t B = m.blockSize;
  chunks_ = vk::chunkUnits(
      m.blockRows,
      {vk::storageLayout(limits, 4, [&](uint32_t br) { return m.blockRowStart[br] * blockBytes; }),
       vk::storageLayout(limits, 8,
                         [&](uint32_t br) {  // first byte of the tables of block row br
                           return br * B >= n_ ? VkDeviceSize(tables.entries.size()) * 8
                                               : VkDeviceSize(bake::aliasTableStart(m, br * B)) * 8;
                         })},
      "temporal GI: a block row of the matrix");
  prep_ = vk::createComputePipeline(ctx, spv_gi_temporal_prep_comp, "gi temporal prep");
  sample_ = vk::createComputePipeline(ctx, spv_gi_temporal_comp, "gi temporal");
  history_ = std::make_unique<fg::HistoryStore>();
}

TemporalGather::~TemporalGather() = default;

VkDeviceSize TemporalGather::bytes() const {
  const VkDeviceSize total = blocks_->bytes() + gi::bytesOf({&rowWeight_, &tables_, &gathered_});
  // The history: two copies each of B0 (with the control) and H.
  return total + 2 * (VkDeviceSize(padded_ + 1) * 16 + VkDeviceSize(padded_) * 16);
}

VkDeviceSize TemporalGather::tableBytes() const { return tables_.size + rowWeight_.size; }

fg::BufferHandle TemporalGather::addToGraph(fg::Graph& graph, fg::BufferHandle b0, fg::BufferHandle h) {
  const fg::HistoryBuffer state = graph.useHistory(*history_, "gi temporal primary", {VkDeviceSize(padded_ + 1) * 16});
  const fg::HistoryBuffer hist = graph.useHistory(*history_, "gi temporal irradiance", {VkDeviceSize(padded_) * 16});
  const bool valid = state.valid && hist.valid;
  const uint32_t frame = frame_++;

  const fg::BufferHandle columnColour = gi::import(graph, "gi temporal column colours", blocks_->columnColour);
  struct Prep {
    fg::BufferHandle b0, previous, current, y, columnColour;
  };
  const auto& prep = graph.addPass<Prep>(
      "gi temporal prep",
      [&](fg::PassBuilder& b, Prep& d) {
        d.b0 = b.read(b0, fg::Access::StorageReadCompute);
        d.previous = b.read(state.previous, fg::Access::StorageReadCompute);
        d.current = b.write(state.current, fg::Access::StorageWriteCompute);
        d.y = b.write(gi::import(graph, "gi temporal y", gathered_), fg::Access::StorageWriteCompute);
        d.columnColour = b.read(columnColour, fg::Access::StorageReadCompute);
      },
      [this, valid](const Prep& d, fg::PassContext& pc) {
        vk::DescriptorWrites w;
        gi::storageBuffers(w, 0, {pc.buffer(d.b0), pc.buffer(d.previous), pc.buffer(d.current), pc.buffer(d.y),
                                  pc.buffer(d.columnColour)});
        gpu::GiTemporalPush push{};
        push.counts = glm::uvec4(n_, padded_, valid ? 1u : 0u, 0);
        push.params = glm::vec4(options_.blend, bake::kChangeGain, 0, 0);
        gi::dispatch(ctx_, pc.cmd, prep_, w, push, 1);
      });

  struct Sample {
    fg::BufferHandle rowStart, column, data, rowColour, rowWeight, tables, y, state, previous, current, h;
  };
  const fg::BufferHandle rowStart = gi::import(graph, "gi temporal block rows", blocks_->rowStart),
                         column = gi::import(graph, "gi temporal block columns", blocks_->column),
                         data = gi::import(graph, "gi temporal blocks", blocks_->data),
                         rowColour = gi::import(graph, "gi temporal row colours", blocks_->rowColour),
                         rowWeight = gi::import(graph, "gi temporal row weights", rowWeight_),
                         tables = gi::import(graph, "gi temporal alias tables", tables_);
  const auto& sample = graph.addPass<Sample>(
      "gi temporal",
      [&](fg::PassBuilder& b, Sample& d) {
        const fg::Access R = fg::Access::StorageReadCompute;
        d.rowStart = b.read(rowStart, R);
        d.column = b.read(column, R);
        d.data = b.read(data, R);
        d.rowColour = b.read(rowColour, R);
        d.rowWeight = b.read(rowWeight, R);
        d.tables = b.read(tables, R);
        d.y = b.read(prep.y, R);
        d.state = b.read(prep.current, R);
        d.previous = b.read(hist.previous, R);
        d.current = b.write(hist.current, fg::Access::StorageWriteCompute);
        d.h = b.write(h, fg::Access::StorageWriteCompute);
      },
      [this, valid, frame](const Sample& d, fg::PassContext& pc) {
        const VkDescriptorType S = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
        for (const vk::UnitChunk& c : chunks_) {
          const vk::BindingWindow &data = c.windows[0], &table = c.windows[1];
          vk::DescriptorWrites w;
          gi::storageBuffers(w, 0, {pc.buffer(d.rowStart), pc.buffer(d.column)});
          w.buffer(2, S, pc.buffer(d.data), data.offset, data.range);
          gi::storageBuffers(w, 3, {pc.buffer(d.rowColour), pc.buffer(d.rowWeight)});
          w.buffer(5, S, pc.buffer(d.tables), table.offset, table.range);
          gi::storageBuffers(w, 6, {pc.buffer(d.y), pc.buffer(d.state), pc.buffer(d.previous), pc.buffer(d.current),
                                    pc.buffer(d.h)});
          gpu::GiTemporalPush push{};
          const gi::RowRange rows = gi::chunkRows(c, blockSize_, n_);
          push.counts = glm::uvec4(n_, blockSize_, rows.first, uint32_t(data.firstElement));
          push.sampling = glm::uvec4(options_.samples, options_.seed, frame, uint32_t(table.firstElement));
          push.extra = glm::uvec4(padded_, valid ? 1u : 0u, 0, 0);
          push.params = glm::vec4(globalScale_, 0, 0, 0);
          gi::dispatch(ctx_, pc.cmd, sample_, w, push, gi::groups(rows.count));
        }
      });
  return sample.h;
}

}  // namespace bounce::passes
