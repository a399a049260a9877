#pragma once
// The tracing of form-factor, sender-sample and vertex-gather rows (private to engine/bake;
// form_factors.h): a Tracer casts one row's rays (ray_sequence.h) into the RayScene and counts
// the hits per patch; traceRows() runs it over all rows in parallel, deterministically.
#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <vector>

#include "engine/bake/form_factors.h"
#include "engine/bake/progress.h"
#include "engine/bake/ray_scene.h"
#include "engine/bake/sparse.h"

namespace bounce::bake::rays {

constexpr unsigned kBatch = 256;  // rays per rtcIntersect1M call

// One triangle of the patch being traced, ready for sampling.
struct SampleTriangle {
  glm::vec3 v0, e1, e2;  // v0 + b1 e1 + b2 e2
  glm::vec3 n, t, b;     // unit normal oriented like the patch, and a basis around it
  float offset;          // origin offset along n
};

// A block of consecutive rows, written by one task.
struct RowBlock {
  std::vector<uint32_t> rowLength;
  std::vector<uint32_t> column;
  std::vector<float> value;
};

struct Scratch {
  std::vector<uint32_t> count;    // per patch, zero between rows
  std::vector<uint32_t> touched;  // patches with a non-zero count in this row
  std::vector<SampleTriangle> tris;
  std::vector<float> cdf;
  std::vector<RTCRayHit> rays;
};

struct Tracer {
  const scene::Scene& scene;
  const PatchSet& ps;
  const FormFactorOptions& options;
  RTCScene rtc;
  const std::vector<uint32_t>* const* hitInfo;  // per Embree geometry ID: per primID
  const std::vector<uint32_t>* firstTriangle = nullptr;  // vertex gather: per vertex, its first triangle
  // Sender samples: counts go to (patch j, the nearest of j's samplesPerPatch samples to the hit
  // point), column j * samplesPerPatch + s, instead of to j.
  bool senderSamples = false;

  // Traces sc.rays[0..n) and counts their hits per patch (sc.count, sc.touched).
  void countHits(Scratch& sc, uint32_t n) const;
  // The column of the sample of patch j nearest to the hit of rh.
  uint32_t nearestSample(uint32_t j, const RTCRayHit& rh) const;
  // Appends the counted row (count / R per patch hit, columns ascending) and clears the counts.
  static void emitRow(Scratch& sc, uint32_t R, RowBlock& out);
  // Fills one ray: origin o, unit direction d.
  static void setRay(RTCRayHit& rh, const glm::vec3& p, const glm::vec3& dir, uint32_t id);
  // Traces the rays of render vertex v about its normal (vertex gather) and appends its row.
  void traceVertex(uint32_t v, uint32_t R, uint32_t seed, Scratch& sc, RowBlock& out) const;
  // Traces the R rays of patch i and appends its sorted row to out.
  void tracePatch(uint32_t i, Scratch& sc, RowBlock& out) const;
};

// Rows 0..rows-1 traced in parallel blocks (at most ~256, one progress report each) by
// traceRow(row, scratch, block), concatenated in row order: the result does not depend on the
// thread count.
template <class TraceRow>
SparseMatrix traceRows(uint32_t rows, uint32_t cols, uint32_t countSize, unsigned jobs, const char* stage,
                       const Progress& progress, const TraceRow& traceRow) {
  const uint32_t blockCount = std::max<uint32_t>(1, std::min<uint32_t>(rows, 256));
  const uint32_t blockSize = std::max<uint32_t>(1, (rows + blockCount - 1) / blockCount);
  const uint32_t blocks = (rows + blockSize - 1) / blockSize;
  std::vector<RowBlock> out(blocks);
  std::atomic<uint32_t> rowsDone{0};
  tbb::enumerable_thread_specific<Scratch> scratch([&] {
    Scratch s;
    s.count.assign(countSize, 0);
    s.rays.resize(kBatch);
    return s;
  });
  unsigned threads = jobs ? jobs : unsigned(tbb::info::default_concurrency());
  tbb::task_arena arena(int(std::max(1u, threads)));
  arena.execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<uint32_t>(0, blocks, 1),
        [&](const tbb::blocked_range<uint32_t>& range) {
          FlushDenormals ftz;
          Scratch& sc = scratch.local();
          for (uint32_t blk = range.begin(); blk != range.end(); ++blk) {
            RowBlock& block = out[blk];
            uint32_t first = blk * blockSize, last = std::min(rows, first + blockSize);
            block.rowLength.reserve(last - first);
            for (uint32_t i = first; i < last; ++i) {
              progress.throwIfCancelled();
              traceRow(i, sc, block);
            }
            uint32_t done = rowsDone.fetch_add(last - first) + (last - first);
            progress(stage, double(done) / double(rows));
          }
        },
        tbb::simple_partitioner());
  });
  // Concatenate the blocks in row order, freeing each as it is copied (peak about 2 nnz).
  SparseMatrix M;
  M.rows = rows;
  M.cols = cols;
  M.rowStart.assign(size_t(rows) + 1, 0);
  uint64_t nnz = 0;
  for (const RowBlock& b : out) nnz += b.value.size();
  M.column.reserve(nnz);
  M.value.reserve(nnz);
  uint32_t r = 0;
  for (RowBlock& b : out) {
    for (uint32_t len : b.rowLength) {
      M.rowStart[r + 1] = M.rowStart[r] + len;
      ++r;
    }
    M.column.insert(M.column.end(), b.column.begin(), b.column.end());
    M.value.insert(M.value.end(), b.value.begin(), b.value.end());
    b = RowBlock();
  }
  return M;
}

}  // namespace bounce::bake::rays
