#include "engine/bake/products.h"

#include <string>

#include "engine/error.h"

namespace bounce::bake {

std::vector<glm::dvec3> multiply(const DenseRGB& m, const std::vector<glm::vec3>& x) {
  const size_t nn = size_t(m.n) * m.n;
  for (int c = 0; c < 3; ++c)
    if (m.channel[c].size() != nn)
      throw Error("multiply: a " + std::to_string(m.n) + " x " + std::to_string(m.n) + " matrix with " +
                  std::to_string(m.channel[c].size()) + " entries in channel " + std::to_string(c));
  if (x.size() != m.n)
    throw Error("multiply: a vector of " + std::to_string(x.size()) + " entries for a " +
                std::to_string(m.n) + " x " + std::to_string(m.n) + " matrix");
  std::vector<glm::dvec3> y(m.n, glm::dvec3(0.0));
  for (int c = 0; c < 3; ++c) {
    std::vector<double> xc(m.n);
    for (uint32_t j = 0; j < m.n; ++j) xc[j] = x[j][c];
    for (uint32_t i = 0; i < m.n; ++i) {
      const float* row = m.channel[c].data() + size_t(i) * m.n;
      double s = 0;
      for (uint32_t j = 0; j < m.n; ++j) s += double(row[j]) * xc[j];
      y[i][c] = s;
    }
  }
  return y;
}

std::vector<glm::dvec3> multiply(const SparseMatrix& F, const std::vector<glm::vec3>& x) {
  if (x.size() != F.cols || F.rowStart.size() != size_t(F.rows) + 1)
    throw Error("multiply: a vector of " + std::to_string(x.size()) + " entries for " + std::to_string(F.rows) +
                " x " + std::to_string(F.cols) + " form factors");
  std::vector<glm::dvec3> y(F.rows, glm::dvec3(0.0));
  for (uint32_t i = 0; i < F.rows; ++i)
    for (uint64_t k = F.rowStart[i]; k < F.rowStart[i + 1]; ++k)
      y[i] += double(F.value[k]) * glm::dvec3(x[F.column[k]]);
  return y;
}

}  // namespace bounce::bake
