#pragma once
// Baking a patch store (patch_store.h) out of core: the render mesh (bake::refineScene) and the
// patches (bake::buildPatches), then the rows chunk by chunk - each chunk's sender-sample rows
// traced, its form-factor rows summed from them, the chunk written and forgotten - into a
// temporary file renamed over `path` at the end. Memory holds the render mesh, its ray scene,
// the patches and one chunk's rows: never N x N, never all of F.
//
// The rows equal bake::computeFormFactors' and bake::computeSenderSampleFormFactors' for the same
// options: the same rays (per patch, by its seed), and F_ij is the sender row's ray counts of
// patch j summed (each value is a count over R, recovered exactly) and divided by R as the
// global bake divides them.
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "engine/bake/progress.h"
#include "engine/local/patch_store.h"
#include "engine/scene/scene.h"

namespace bounce::local {

struct StoreBakeOptions {
  uint32_t patchesPerChunk = kStorePatchesPerChunk;  // a power of two, 1..kMaxStorePatchesPerChunk
  unsigned jobs = 0;                                 // threads; 0: all cores
};

struct StoreBakeStats {
  uint32_t patches = 0, samplesPerPatch = 0, chunks = 0, patchesPerChunk = 0;
  float patchSize = 0;  // the size used
  uint32_t renderVertices = 0, renderTriangles = 0;
  uint64_t formFactorNonZeros = 0, senderNonZeros = 0;
  uint64_t rays = 0;
  double rowSumMin = 0, rowSumMean = 0, rowSumMax = 0;  // of F
  uint64_t bytes = 0;  // the file's
  // "patches" (render mesh and patches), "form factors" (the ray scene and the rows), "write"
  // (chunks encoded, checksummed and written; the table, the header, the rename).
  std::vector<std::pair<std::string, double>> stageSeconds;
};

// Writes the store of `source` for `params` to `path` (its folder must exist). Progress: the
// stages of refineScene and buildPatches, then "form factors" after every chunk. Throws
// bounce::Error for bad parameters (rays outside 16..2^20, samples outside 1..64, a chunk size
// that is not a power of two, jobs above 4096) or a failed write, naming the path;
// bake::Cancelled when cancelled. Whatever it throws, neither the store nor its temporary file
// is left behind, and an existing file at `path` is untouched.
StoreBakeStats bakeStore(const scene::Scene& source, const StoreParams& params, const std::filesystem::path& path,
                         const StoreBakeOptions& options = {}, const bake::Progress& progress = {});

// The store at `path` if it opens valid for this scene and these parameters (and `force` is
// false), else a new one baked there (its folder made). What happened goes to *log as lines -
// "<path>: loaded", "<path>: <why>, baking", "wrote <path>" - or to stdout when log is null.
// Throws as bakeStore does, and bounce::Error if the new store does not open.
PatchStore openOrBakeStore(const std::filesystem::path& path, const scene::Scene& source, const StoreParams& params,
                           const StoreBakeOptions& options = {}, const bake::Progress& progress = {},
                           std::string* log = nullptr, bool force = false);

}  // namespace bounce::local
