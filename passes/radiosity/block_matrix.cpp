#include "passes/radiosity/block_matrix.h"

#include <algorithm>
#include <vector>

#include "engine/error.h"
#include "passes/radiosity/buffers.h"

namespace bounce::passes {

GpuBlockMatrix::GpuBlockMatrix(const vk::Context& ctx, const bake::CompressedMatrix& m, uint32_t rows,
                               VkBufferUsageFlags dataUsage, const std::string& prefix, const std::string& what) {
  std::vector<uint32_t> words;
  try {
    words = bake::gpuBlockWords(m);  // validates the matrix
  } catch (const Error& e) {
    throw Error(what + ": " + e.what());
  }
  if (rows < m.n) throw Error(what + ": " + std::to_string(rows) + " rows for " + std::to_string(m.n) + " patches");
  rowStart = gi::uploadBuffer(ctx, m.blockRowStart, (prefix + " block rows").c_str());
  column = gi::uploadBuffer(ctx, m.blockColumn, (prefix + " block columns").c_str());
  data = gi::uploadBuffer(ctx, words, (prefix + " blocks").c_str(), dataUsage);
  rowColour = gi::uploadBuffer(ctx, m.rowColour, (prefix + " row colours").c_str());
  std::vector<float> columns(size_t(rows) * 4, 0.0f);
  std::copy(m.columnColour.begin(), m.columnColour.end(), columns.begin());
  columnColour = gi::uploadBuffer(ctx, columns, (prefix + " column colours").c_str());
}

VkDeviceSize GpuBlockMatrix::bytes() const {
  return gi::bytesOf({&rowStart, &column, &data, &rowColour, &columnColour});
}

}  // namespace bounce::passes
