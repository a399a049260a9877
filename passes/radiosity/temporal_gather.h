#pragma once
// Temporal radiosity as a frame-graph node pair (engine/bake/temporal.h has the method and its
// CPU reference; docs/radiosity.md describes it):
//   gi temporal prep: the change of B0, this frame's blend a and y = B0 - (1 - a) B0_prev
//   gi temporal:      Q samples per patch of the compressed matrix through the alias tables;
//                     H = (1 - a) H_prev + est(T y)
// B0 and H of the last temporal frame are history resources of the graph (fg::HistoryStore,
// kept by this object; their two copies live in the pool the graph executes with). The
// blocks are read in the gather's GPU layout (docs/bake-format.md), in chunks of whole block
// rows whose block data and alias entries each fit one binding. Cost per frame O(N Q).
#include <cstdint>
#include <memory>
#include <vector>

#include "engine/bake/alias_table.h"
#include "engine/bake/compression.h"
#include "engine/bake/temporal.h"
#include "engine/vk/binding_limits.h"
#include "engine/vk/pipeline.h"
#include "engine/vk/resources.h"
#include "framegraph/graph.h"
#include "passes/radiosity/block_matrix.h"

namespace bounce::passes {

class TemporalGather {
 public:
  // Uploads the matrix and the tables. Throws bounce::Error for bad options or tables that do
  // not belong to the matrix. maxBindingBytes caps every binding (0: the device's limits;
  // vk::BindingLimits), so tests can run the chunked path on small matrices.
  TemporalGather(const vk::Context& ctx, const bake::CompressedMatrix& m, const bake::RowAliasTables& tables,
                 const bake::TemporalOptions& options, VkDeviceSize maxBindingBytes = 0);
  ~TemporalGather();

  // b0: vec4 per patch, paddedCount() entries (the padding zero); h: where H goes (vec4 per
  // patch, at least patchCount()). Returns the version of h written. Each call is one frame
  // of the random streams (frame() counts them).
  fg::BufferHandle addToGraph(fg::Graph& graph, fg::BufferHandle b0, fg::BufferHandle h);

  uint32_t patchCount() const { return n_; }
  uint32_t paddedCount() const { return padded_; }
  uint32_t frame() const { return frame_; }
  const bake::TemporalOptions& options() const { return options_; }
  uint32_t settleFrames() const { return bake::settleFrames(options_); }
  // Dispatches per frame: chunks of whole block rows that fit the bindings.
  uint32_t chunkCount() const { return uint32_t(chunks_.size()); }
  VkDeviceSize bytes() const;       // its buffers, the history copies included
  VkDeviceSize tableBytes() const;  // the alias tables and row weights alone

 private:
  const vk::Context& ctx_;
  bake::TemporalOptions options_;
  uint32_t n_ = 0, padded_ = 0, blockSize_ = 0, frame_ = 0;
  float globalScale_ = 1;
  vk::Pipeline prep_, sample_;
  std::unique_ptr<GpuBlockMatrix> blocks_;
  vk::Buffer rowWeight_, tables_, gathered_;
  std::vector<vk::UnitChunk> chunks_;  // block rows; windows: block data, alias entries
  std::unique_ptr<fg::HistoryStore> history_;
};

}  // namespace bounce::passes
