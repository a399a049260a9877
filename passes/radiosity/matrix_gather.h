#pragma once
// gi gather: the incident indirect irradiance per patch H = T B0, one product with the baked
// multi-bounce matrix T whatever its bounces (K or infinitely many):
//   block-compressed (gi_gather.glsl; format: docs/bake-format.md): reads x = B0 times the
//     matrix's column colour factors, which gi inject writes into this node's input buffer;
//     the block data through texel views, one per chunk of whole block rows
//   dense fp32 (gi_gather_dense.comp): one matrix per channel, rows padded to 64, read from
//     storage bindings of whole 64-row groups
#include <cstdint>
#include <optional>
#include <vector>

#include "engine/bake/bake.h"
#include "engine/vk/binding_limits.h"
#include "engine/vk/pipeline.h"
#include "engine/vk/resources.h"
#include "framegraph/graph.h"
#include "passes/radiosity/block_matrix.h"

namespace bounce::passes {

class MatrixGather {
 public:
  // Throws bounce::Error if the bake's matrix does not match its patches or the device.
  MatrixGather(const vk::Context& ctx, const bake::Bake& bake, const vk::BindingLimits& limits);

  bool compressed() const { return compressed_; }
  // Rows of the vectors it reads (B0 or x, their padding zero): whole blocks, whole groups.
  uint32_t inputRows() const { return inputRows_; }
  // Compressed: the buffers gi inject reads (column colours) and writes (x): its targets.
  fg::BufferHandle importColumnColours(fg::Graph& graph) const;
  fg::BufferHandle importInput(fg::Graph& graph) const;
  // input: x (compressed, as gi inject wrote it) or B0 (dense); h: vec4 per patch. Returns the
  // version of h written.
  fg::BufferHandle addToGraph(fg::Graph& graph, fg::BufferHandle input, fg::BufferHandle h);

  VkDeviceSize bytes() const;

 private:
  void createCompressed(const vk::Context& ctx, const bake::CompressedMatrix& m, const vk::BindingLimits& limits);
  void createDense(const vk::Context& ctx, const bake::DenseRGB& m, const vk::BindingLimits& limits);

  const vk::Context& ctx_;
  bool compressed_ = false, uniformX_ = false;
  uint32_t n_ = 0, padded_ = 0, inputRows_ = 0, blockSize_ = 0;
  float globalScale_ = 1;
  vk::Pipeline pipeline_;
  // Units of unitRows_ rows (block rows, or groups of 64 rows); windows: the block data's, or
  // each channel's rows.
  std::vector<vk::UnitChunk> chunks_;
  uint32_t unitRows_ = 0;
  std::optional<GpuBlockMatrix> blocks_;    // compressed, with a view of its data per chunk
  std::vector<vk::BufferView> dataViews_;
  vk::Buffer x_;          // compressed: x = B0 * column colours
  vk::BufferView xView_;  // where x does not fit a uniform buffer
  vk::Buffer dense_[3];   // dense: r, g, b rows
};

}  // namespace bounce::passes
