#include "passes/radiosity/sparse_rows.h"

#include <cstring>
#include <limits>
#include <utility>

#include "engine/error.h"
#include "passes/radiosity/buffers.h"

namespace bounce::passes {

SparseRows::SparseRows(const vk::Context& ctx, const std::vector<uint64_t>& rowStart, std::vector<uint32_t> words,
                       uint32_t wordsPerEntry, const vk::BindingLimits& limits, Names names)
    : names_(std::move(names)) {
  const std::string& name = names_.entries;
  if (rowStart.empty() || rowStart.back() * wordsPerEntry > words.size() ||
      rowStart.back() > std::numeric_limits<uint32_t>::max())
    throw Error("radiosity: the " + name + " have inconsistent sparse rows");
  rows_ = uint32_t(rowStart.size() - 1);
  const VkDeviceSize entryBytes = VkDeviceSize(wordsPerEntry) * 4;
  chunks_ = vk::chunkUnits(
      rows_, {vk::texelLayout(limits, entryBytes, [&](uint32_t r) { return VkDeviceSize(rowStart[r]) * entryBytes; })},
      "radiosity: a row of the " + name);
  starts_ = gi::uploadBuffer(ctx, std::vector<uint32_t>(rowStart.begin(), rowStart.end()), names_.starts.c_str());
  words.resize(std::max<size_t>(words.size(), wordsPerEntry), 0);  // an empty matrix still binds an entry
  entries_ = gi::uploadBuffer(ctx, words, names_.entries.c_str(), VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT);
  const VkFormat format = wordsPerEntry == 2 ? VK_FORMAT_R32G32_UINT : VK_FORMAT_R32_UINT;
  for (const vk::UnitChunk& c : chunks_) {
    const vk::BindingWindow& w = c.windows[0];
    views_.emplace_back(ctx, entries_.buffer, format, w.offset,
                        std::min<VkDeviceSize>(w.range, entries_.size - w.offset));
  }
}

SparseRows SparseRows::formFactors(const vk::Context& ctx, const bake::SparseMatrix& F, uint32_t rows,
                                   uint64_t maxColumns, const vk::BindingLimits& limits, Names names) {
  const std::string name = names.entries;
  if (F.rows != rows || F.rowStart.size() != size_t(rows) + 1 || F.column.size() != F.value.size() ||
      F.rowStart.back() != F.value.size() || F.value.size() > std::numeric_limits<uint32_t>::max())
    throw Error("radiosity: the bake's " + name + " have inconsistent sparse rows");
  if (F.cols > maxColumns)
    throw Error("radiosity: " + name + " of " + std::to_string(F.cols) + " columns for " + std::to_string(rows) +
                " patches");
  std::vector<uint32_t> words(2 * F.value.size());
  for (size_t k = 0; k < F.value.size(); ++k) {
    if (F.column[k] >= F.cols)
      throw Error("radiosity: a form factor in column " + std::to_string(F.column[k]) + " of " +
                  std::to_string(F.cols));
    words[2 * k] = F.column[k];
    std::memcpy(&words[2 * k + 1], &F.value[k], 4);
  }
  return SparseRows(ctx, F.rowStart, std::move(words), 2, limits, std::move(names));
}

fg::BufferHandle SparseRows::importStarts(fg::Graph& graph) const {
  return gi::import(graph, names_.starts.c_str(), starts_);
}

fg::BufferHandle SparseRows::importEntries(fg::Graph& graph) const {
  return gi::import(graph, names_.entries.c_str(), entries_);
}

}  // namespace bounce::passes
