#include "engine/bake/matrix_checks.h"

#include <algorithm>
#include <string>
#include <thread>

#include "engine/error.h"

namespace bounce::bake::detail {

void checkBlockSize(uint32_t b, const char* what) {
  if (b != 8 && b != 16)
    throw Error(std::string(what) + ": block size " + std::to_string(b) + ", expected 8 or 16");
}

void checkDense(const DenseRGB& m, const char* what) {
  const size_t nn = size_t(m.n) * m.n;
  for (int c = 0; c < 3; ++c)
    if (m.channel[c].size() != nn)
      throw Error(std::string(what) + ": a " + std::to_string(m.n) + " x " + std::to_string(m.n) +
                  " matrix with " + std::to_string(m.channel[c].size()) + " entries in channel " +
                  std::to_string(c));
}

void checkFormFactorsFit(const SparseMatrix& F, uint32_t n, const char* what) {
  if (F.rows != n || F.rowStart.size() != size_t(n) + 1 || F.column.size() != F.value.size() ||
      F.rowStart.back() != F.value.size())
    throw Error(std::string(what) + ": form factors of " + std::to_string(F.rows) + " rows for " + std::to_string(n) +
                " patches, or inconsistent rows");
  for (uint32_t c : F.column)
    if (c >= n)
      throw Error(std::string(what) + ": a form factor in column " + std::to_string(c) + " of " + std::to_string(n));
}

void checkCompressed(const CompressedMatrix& m, const char* what) {
  if (std::string problem = validate(m); !problem.empty())
    throw Error(std::string(what) + ": compressed matrix: " + problem);
}

unsigned threadCount(unsigned jobs) { return jobs ? jobs : std::max(1u, std::thread::hardware_concurrency()); }

}  // namespace bounce::bake::detail
