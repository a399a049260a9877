#pragma once
// Sparse rows (CSR) on the GPU, as the GI shaders read them (gi_sparse_row.glsl,
// gi_vertex_gather.comp): the row starts (one uint per row and one past the last) in a storage
// buffer, the entries of `wordsPerEntry` uints each in a buffer read through texel views - one
// view per chunk of whole rows that fits the device's texel-buffer limits (BindingLimits), the
// shader subtracting the chunk's firstElement from the row starts.
//   F, F's sender-sample columns:  2 words an entry (column, the value's float bits), RG32UI
//   the vertex gather:             1 word an entry (patch | ray count << 22), R32UI
#include <cstdint>
#include <string>
#include <vector>

#include "engine/bake/sparse.h"
#include "engine/vk/binding_limits.h"
#include "engine/vk/resources.h"
#include "framegraph/graph.h"

namespace bounce::passes {

class SparseRows {
 public:
  SparseRows() = default;
  // The names of the two buffers in the graph (and in error messages).
  struct Names {
    std::string starts, entries;
  };
  // rowStart: rows + 1 offsets (in entries) into `words`. Throws bounce::Error naming the
  // entries when a row does not fit one texel view or the offsets exceed 32 bits.
  SparseRows(const vk::Context& ctx, const std::vector<uint64_t>& rowStart, std::vector<uint32_t> words,
             uint32_t wordsPerEntry, const vk::BindingLimits& limits, Names names);
  // F's (or its sender-sample columns') non-zeros as (column, value bits), after checking that
  // the matrix is consistent with `rows` rows and at most `maxColumns` columns.
  static SparseRows formFactors(const vk::Context& ctx, const bake::SparseMatrix& F, uint32_t rows, uint64_t maxColumns,
                                const vk::BindingLimits& limits, Names names);

  explicit operator bool() const { return bool(entries_); }
  uint32_t rows() const { return rows_; }
  const std::vector<vk::UnitChunk>& chunks() const { return chunks_; }  // units: rows
  VkBufferView view(size_t chunk) const { return views_[chunk].view; }
  // Imported into the graph under the names given at construction.
  fg::BufferHandle importStarts(fg::Graph& graph) const;
  fg::BufferHandle importEntries(fg::Graph& graph) const;
  VkDeviceSize bytes() const { return starts_.size + entries_.size; }

 private:
  Names names_;
  uint32_t rows_ = 0;
  vk::Buffer starts_, entries_;
  std::vector<vk::UnitChunk> chunks_;
  std::vector<vk::BufferView> views_;
};

}  // namespace bounce::passes
