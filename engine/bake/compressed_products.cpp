// Reading a compressed matrix on the CPU: decompressMatrix() and the products (the CPU reference
// of the GPU gather over the block format).
#include <algorithm>

#include "engine/bake/compression.h"
#include "engine/bake/matrix_checks.h"
#include "engine/bake/products.h"
#include "engine/error.h"

namespace bounce::bake {

using detail::checkCompressed;

DenseRGB decompressMatrix(const CompressedMatrix& m) {
  checkCompressed(m, "decompress");
  const uint32_t n = m.n, b = m.blockSize;
  DenseRGB out;
  out.n = n;
  for (auto& ch : out.channel) ch.assign(size_t(n) * n, 0.0f);
  for (uint32_t br = 0; br < m.blockRows; ++br)
    for (uint32_t k = m.blockRowStart[br]; k < m.blockRowStart[br + 1]; ++k) {
      const uint32_t* words = m.blockWords(k);
      const BlockMap map = decodeBlockMap(words);
      for (uint32_t i = 0; i < b; ++i)
        for (uint32_t j = 0; j < b; ++j) {
          const uint32_t row = br * b + i, col = m.blockColumn[k] * b + j, e = i * b + j;
          if (row >= n || col >= n) continue;
          const float t = float(blockCode(words, e)) / 255.0f;
          const glm::vec3 chroma = blockRowChroma(words, b, i);
          for (int c = 0; c < 3; ++c)
            out.channel[c][size_t(row) * n + col] = m.rowColour[size_t(row) * 4 + c] *
                                                    m.columnColour[size_t(col) * 4 + c] * m.globalScale *
                                                    (map.scale[c] * (t * t) + map.offset[c] * t) * chroma[c];
        }
    }
  return out;
}

std::vector<glm::dvec3> multiply(const CompressedMatrix& m, const std::vector<glm::vec3>& x) {
  checkCompressed(m, "multiply");
  if (x.size() != m.n)
    throw Error("multiply: a vector of " + std::to_string(x.size()) + " entries for a compressed " +
                std::to_string(m.n) + " x " + std::to_string(m.n) + " matrix");
  const uint32_t n = m.n, b = m.blockSize;
  std::vector<glm::dvec3> y(n, glm::dvec3(0.0));
  for (uint32_t br = 0; br < m.blockRows; ++br)
    for (uint32_t k = m.blockRowStart[br]; k < m.blockRowStart[br + 1]; ++k) {
      const uint32_t* words = m.blockWords(k);
      const BlockMap map = decodeBlockMap(words);
      const glm::dvec3 scale = double(m.globalScale) * glm::dvec3(map.scale);
      const glm::dvec3 offset = double(m.globalScale) * glm::dvec3(map.offset);
      for (uint32_t i = 0; i < b && br * b + i < n; ++i) {
        glm::dvec3 sum(0.0), plain(0.0);
        for (uint32_t j = 0; j < b; ++j) {
          const uint32_t col = m.blockColumn[k] * b + j, e = i * b + j;
          if (col >= n) break;
          const double t = double(blockCode(words, e)) / 255.0;
          const glm::dvec3 xc = glm::dvec3(x[col]) * glm::dvec3(m.columnColour[size_t(col) * 4],
                                                                m.columnColour[size_t(col) * 4 + 1],
                                                                m.columnColour[size_t(col) * 4 + 2]);
          sum += (t * t) * xc;
          plain += t * xc;
        }
        const uint32_t row = br * b + i;
        y[row] += glm::dvec3(m.rowColour[size_t(row) * 4], m.rowColour[size_t(row) * 4 + 1],
                             m.rowColour[size_t(row) * 4 + 2]) *
                  glm::dvec3(blockRowChroma(words, b, i)) * (scale * sum + offset * plain);
      }
    }
  return y;
}

std::vector<glm::dvec3> multiplyTransport(const CompressedMatrix& m, const SparseMatrix& F,
                                          const std::vector<glm::vec3>& x) {
  std::vector<glm::dvec3> y = multiply(m, x);
  if (!m.firstBounceSeparate) return y;
  detail::checkFormFactorsFit(F, m.n, "multiply");
  const std::vector<glm::dvec3> first = multiply(F, x);
  for (uint32_t i = 0; i < m.n; ++i) y[i] += first[i];
  return y;
}

}  // namespace bounce::bake
