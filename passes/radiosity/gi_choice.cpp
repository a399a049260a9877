#include "passes/radiosity/gi_choice.h"

namespace bounce::passes {

GiChoice chooseGi(const bake::Bake& bake) {
  GiChoice c;
  // With sender samples the first bounce reads their columns in place of F's.
  const bake::SparseMatrix& first = bake.senderFormFactors.rowStart.empty() ? bake.formFactors : bake.senderFormFactors;
  c.gatherBytes = bake.params.compression == bake::Compression::None ? bake.dense.bytes()
                                                                     : bake::storedBytes(bake.matrix, first);
  const int K = bake.params.bounces;
  if (K == bake::kInfiniteBounces || K < 1) return c;
  c.sparseBytes = uint64_t(K) * bake.formFactors.nonZeros() * 8;
  if (c.sparseBytes < c.gatherBytes) {
    c.method = GiMethod::Iterative;
    c.iterativeSparse = true;
    c.iterativeBounces = K;
  }
  return c;
}

}  // namespace bounce::passes
