#pragma once
// Compressed sparse rows (CSR) of float values: the form-factor matrix F.
#include <cstdint>
#include <vector>

namespace bounce::bake {

struct SparseMatrix {
  uint32_t rows = 0, cols = 0;
  std::vector<uint64_t> rowStart;  // rows + 1 entries
  std::vector<uint32_t> column;    // ascending within a row
  std::vector<float> value;

  uint64_t nonZeros() const { return value.size(); }
  double rowSum(uint32_t r) const {
    double s = 0;
    for (uint64_t k = rowStart[r]; k < rowStart[r + 1]; ++k) s += value[k];
    return s;
  }
};

}  // namespace bounce::bake
