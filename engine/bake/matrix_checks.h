#pragma once
// Argument checks shared by the compression's files (private to engine/bake): each throws
// bounce::Error prefixed with `what`, the operation that was given the argument.
#include <cstdint>

#include "engine/bake/block_format.h"
#include "engine/bake/sparse.h"
#include "engine/bake/transport.h"

namespace bounce::bake::detail {

void checkBlockSize(uint32_t blockSize, const char* what);                    // 8 or 16
void checkDense(const DenseRGB& m, const char* what);                         // n x n per channel
void checkFormFactorsFit(const SparseMatrix& F, uint32_t n, const char* what);  // n rows, columns < n
void checkCompressed(const CompressedMatrix& m, const char* what);            // validate(m)
unsigned threadCount(unsigned jobs);  // jobs, or all cores for 0

}  // namespace bounce::bake::detail
