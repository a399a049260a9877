#pragma once
// The rows of a range of patches, for the store's bake (private to engine/local; store_bake.h):
// the sender-sample rows traced with engine/bake's row tracer (ray_tracer.h), exactly as
// bake::computeSenderSampleFormFactors traces them, and F's rows summed from them. engine/bake
// exports the tracing of all rows only; this adapter runs its tracer over one chunk's rows.
#include <cstdint>
#include <memory>

#include "engine/bake/form_factors.h"
#include "engine/bake/progress.h"
#include "engine/bake/sparse.h"

namespace bounce::local::detail {

struct ChunkRows {
  bake::SparseMatrix formFactors;  // count x N
  bake::SparseMatrix sender;       // count x N S
};

class StoreRowTracer {
 public:
  // Builds the ray scene of the render mesh and its patches (the mesh buildPatches was given).
  // Throws bounce::Error for options the form factors reject (rays, jobs, too many samples).
  StoreRowTracer(const scene::Scene& renderScene, const bake::PatchSet& patches,
                 const bake::FormFactorOptions& options);
  ~StoreRowTracer();
  StoreRowTracer(const StoreRowTracer&) = delete;
  StoreRowTracer& operator=(const StoreRowTracer&) = delete;

  // Rows first .. first + count - 1, in parallel (deterministic whatever the thread count).
  // Checks progress's cancellation; reports nothing (the caller reports per chunk).
  void trace(uint32_t first, uint32_t count, const bake::Progress& progress, ChunkRows& out) const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// F's rows from sender-sample rows: each value is a ray count over R (recovered exactly), the
// counts of one patch's samples are summed and divided by R as the tracer divides them. Throws
// bounce::Error if a value is not a count over R.
bake::SparseMatrix formFactorsFromSenderRows(const bake::SparseMatrix& sender, uint32_t samplesPerPatch,
                                             uint32_t patches, uint32_t raysPerPatch);

}  // namespace bounce::local::detail
