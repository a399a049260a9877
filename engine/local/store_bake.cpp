// Baking a patch store out of core (store_bake.h): patches, then chunk after chunk of rows
// traced, written and dropped.
#include "engine/local/store_bake.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <limits>

#include "engine/bake/patches.h"
#include "engine/bake/refine.h"
#include "engine/error.h"
#include "engine/local/store_bake_rows.h"
#include "engine/local/store_bake_write.h"

namespace bounce::local {
namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

void checkOptions(const StoreBakeOptions& o, const std::string& name) {
  const uint32_t P = o.patchesPerChunk;
  if (P == 0 || P > kMaxStorePatchesPerChunk || (P & (P - 1)) != 0)
    throw Error(name + ": " + std::to_string(P) + " patches per chunk is not a power of two in 1.." +
                std::to_string(kMaxStorePatchesPerChunk));
  if (o.jobs > 4096) throw Error(name + ": jobs " + std::to_string(o.jobs) + " is absurd (0 = all cores)");
}

// F's row sums, accumulated chunk by chunk.
struct RowSums {
  double min = std::numeric_limits<double>::infinity(), max = -std::numeric_limits<double>::infinity(), sum = 0;
  void add(const bake::SparseMatrix& F) {
    for (uint32_t r = 0; r < F.rows; ++r) {
      const double s = F.rowSum(r);
      min = std::min(min, s);
      max = std::max(max, s);
      sum += s;
    }
  }
};

}  // namespace

StoreBakeStats bakeStore(const scene::Scene& source, const StoreParams& params, const std::filesystem::path& path,
                         const StoreBakeOptions& options, const bake::Progress& progress) {
  const std::string name = path.string();
  checkOptions(options, name);
  StoreBakeStats stats;
  auto start = Clock::now();
  const float size = params.patches.patchSize > 0 ? params.patches.patchSize
                                                  : bake::patchSizeForCount(source, params.patches.targetCount);
  const scene::Scene render = bake::refineScene(source, size, progress);
  progress.throwIfCancelled();
  const bake::PatchSet patches = bake::buildPatches(render, size, params.patches, progress);
  stats.stageSeconds.emplace_back("patches", secondsSince(start));
  progress.throwIfCancelled();

  const uint32_t N = uint32_t(patches.size()), P = options.patchesPerChunk;
  detail::StoreHeader header;
  header.sceneHash = scene::hashScene(source);
  header.params = params;
  header.params.formFactors.jobs = 0;  // not part of the identity
  header.patchesPerChunk = P;
  header.patchCount = N;
  header.chunkCount = uint32_t((uint64_t(N) + P - 1) / P);
  header.patchSize = patches.patchSize;
  header.renderVertices = uint32_t(render.vertices.size());
  header.renderTriangles = uint32_t(render.triangleCount());

  start = Clock::now();
  progress("form factors", 0);
  bake::FormFactorOptions rays = params.formFactors;
  rays.jobs = options.jobs;
  const detail::StoreRowTracer tracer(render, patches, rays);
  progress.throwIfCancelled();
  detail::StoreWriter writer(path, header, patches);
  double traceSeconds = secondsSince(start), writeSeconds = 0;
  RowSums sums;
  detail::ChunkRows rows;
  for (uint32_t c = 0; c < header.chunkCount; ++c) {
    const uint32_t first = c * P, count = std::min(P, N - first);
    auto t = Clock::now();
    tracer.trace(first, count, progress, rows);
    sums.add(rows.formFactors);
    stats.formFactorNonZeros += rows.formFactors.nonZeros();
    stats.senderNonZeros += rows.sender.nonZeros();
    traceSeconds += secondsSince(t);
    t = Clock::now();
    writer.writeChunk(first, patches, rows);
    writeSeconds += secondsSince(t);
    progress("form factors", double(c + 1) / double(header.chunkCount));
    progress.throwIfCancelled();
  }
  auto t = Clock::now();
  stats.bytes = writer.finish();
  writeSeconds += secondsSince(t);
  stats.stageSeconds.emplace_back("form factors", traceSeconds);
  stats.stageSeconds.emplace_back("write", writeSeconds);

  stats.patches = N;
  stats.samplesPerPatch = patches.samplesPerPatch;
  stats.chunks = header.chunkCount;
  stats.patchesPerChunk = P;
  stats.patchSize = patches.patchSize;
  stats.renderVertices = header.renderVertices;
  stats.renderTriangles = header.renderTriangles;
  stats.rays = uint64_t(N) * params.formFactors.raysPerPatch;
  stats.rowSumMin = sums.min;
  stats.rowSumMax = sums.max;
  stats.rowSumMean = sums.sum / N;
  return stats;
}

PatchStore openOrBakeStore(const std::filesystem::path& path, const scene::Scene& source, const StoreParams& params,
                           const StoreBakeOptions& options, const bake::Progress& progress, std::string* log,
                           bool force) {
  auto say = [log](const std::string& line) {
    if (log) *log += line + "\n";
    else std::printf("%s\n", line.c_str());
  };
  const uint64_t hash = scene::hashScene(source);
  if (!force) {
    StoreOpenResult r = PatchStore::open(path, hash, params);
    if (r.state == StoreState::Ok) {
      say(path.string() + ": loaded");
      return std::move(*r.store);
    }
    say(r.message + ", baking");
  }
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path());
  bakeStore(source, params, path, options, progress);
  StoreOpenResult r = PatchStore::open(path, hash, params);
  if (r.state != StoreState::Ok) throw Error(r.message);
  say("wrote " + path.string());
  return std::move(*r.store);
}

}  // namespace bounce::local

