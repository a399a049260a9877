#pragma once
// Form factors by ray casting with Embree 3: from stratified points on each patch, cosine-
// weighted hemisphere directions (stratified); a ray that hits patch j's front side (either
// side for double-sided materials) adds 1/R to F_ij. Rows are sparse. The estimator has no
// 1/r^2 term, so touching and adjacent patches are no singularity. Ray origins are offset
// relative to the patch size (scale invariant). Multi-threaded (TBB), deterministic for a seed
// whatever the thread count.
#include <cstdint>

#include "engine/bake/patches.h"
#include "engine/bake/progress.h"
#include "engine/bake/sparse.h"

namespace bounce::bake {

struct FormFactorOptions {
  uint32_t raysPerPatch = 1024;  // 16 .. 1<<20
  uint32_t seed = 1;
  unsigned jobs = 0;  // threads; 0: all cores
};

struct FormFactorStats {
  double rowSumMin = 0, rowSumMax = 0, rowSumMean = 0;
  // sum_ij |A_i F_ij - A_j F_ji| / sum_ij (A_i F_ij + A_j F_ji), over all pairs
  double reciprocityError = 0;
  uint64_t rays = 0;
  double seconds = 0;
};

// F for the patches of renderScene (the mesh buildPatches() was given). Throws bounce::Error
// for bad options, bake::Cancelled when cancelled.
SparseMatrix computeFormFactors(const scene::Scene& renderScene, const PatchSet& patches,
                                const FormFactorOptions& options, const Progress& progress = {},
                                FormFactorStats* stats = nullptr);

// The statistics of an F (row sums, reciprocity) without rays/seconds.
FormFactorStats formFactorStats(const SparseMatrix& F, const PatchSet& patches);

}  // namespace bounce::bake
