#include "engine/bake/transport.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <new>
#include <string>
#include <thread>

#include <cblas.h>
#include <lapacke.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "engine/error.h"

namespace bounce::bake {

void validateTransportInputs(const SparseMatrix& F, const std::vector<glm::vec3>& albedo,
                             const char* what) {
  const std::string where = std::string(what) + ": ";
  if (F.rows != F.cols)
    throw Error(where + "the form-factor matrix is " + std::to_string(F.rows) + " x " +
                std::to_string(F.cols) + ", expected square");
  if (F.rowStart.size() != size_t(F.rows) + 1 || F.rowStart.front() != 0 ||
      F.rowStart.back() != F.value.size() || F.column.size() != F.value.size())
    throw Error(where + "the form-factor matrix has inconsistent row starts (" +
                std::to_string(F.rowStart.size()) + " for " + std::to_string(F.rows) + " rows, " +
                std::to_string(F.value.size()) + " values)");
  for (uint32_t r = 0; r < F.rows; ++r) {
    if (F.rowStart[r] > F.rowStart[r + 1] || F.rowStart[r + 1] > F.value.size())
      throw Error(where + "form-factor row " + std::to_string(r) + " starts after its end");
    for (uint64_t k = F.rowStart[r]; k < F.rowStart[r + 1]; ++k) {
      if (F.column[k] >= F.cols || (k > F.rowStart[r] && F.column[k] <= F.column[k - 1]))
        throw Error(where + "form-factor row " + std::to_string(r) +
                    " has columns out of range or not ascending");
      if (!std::isfinite(F.value[k]) || F.value[k] < 0)
        throw Error(where + "form factor (" + std::to_string(r) + ", " + std::to_string(F.column[k]) +
                    ") = " + std::to_string(F.value[k]) + ", expected finite and >= 0");
    }
  }
  if (albedo.size() != F.rows)
    throw Error(where + std::to_string(albedo.size()) + " albedos for " + std::to_string(F.rows) +
                " patches");
  for (size_t i = 0; i < albedo.size(); ++i)
    for (int c = 0; c < 3; ++c)
      if (!(albedo[i][c] >= 0.0f && albedo[i][c] <= 1.0f))  // also rejects NaN
        throw Error(where + "albedo of patch " + std::to_string(i) + " is " +
                    std::to_string(albedo[i][c]) + " in channel " + std::to_string(c) +
                    ", expected in [0, 1]");
}

std::string bouncesName(int bounces) {
  return bounces == kInfiniteBounces ? "inf" : std::to_string(bounces);
}

namespace {

using Clock = std::chrono::steady_clock;

// Sets the OpenBLAS thread count for the lifetime of the object (it is global state).
class BlasThreads {
 public:
  explicit BlasThreads(int threads) : previous_(openblas_get_num_threads()) {
    openblas_set_num_threads(threads);
  }
  ~BlasThreads() { openblas_set_num_threads(previous_); }
  BlasThreads(const BlasThreads&) = delete;
  BlasThreads& operator=(const BlasThreads&) = delete;

 private:
  int previous_;
};

struct Context {
  const SparseMatrix& F;
  const std::vector<glm::vec3>& albedo;
  const Progress& progress;
  double unitsDone = 0, unitsTotal = 1;

  void advance(double units) {
    unitsDone += units;
    progress("transport", std::min(1.0, unitsDone / unitsTotal));
    progress.throwIfCancelled();
  }
};

// ---- Finite K, sparse F: T_{k+1} = F + (F D) T_k as CSR x dense products --------------------
//
// The dense matrices of this chain are stored as panels of kTile columns, each panel n x kTile
// contiguous (element (i, j) at (j / kTile) * n * kTile + i * kTile + j % kTile), and F is cut
// into column chunks of kChunk. One chunk of a panel (kChunk x kTile floats, 256 KiB) stays in
// a core's L2 cache while every row of F's chunk is applied to it, and a row's kTile
// accumulators stay in vector registers. (Rows of a plain row-major matrix, a power-of-two
// stride apart, evict each other from the cache: 3x slower.) Measured on 2 Zen 4 cores: about
// 50 GFLOP/s, against 170 for sgemm, so the sparse product wins below ~25 % non-zeros.
constexpr uint32_t kTile = 32;
constexpr uint32_t kChunk = 2048;
constexpr double kDenseAbove = 0.25;  // fraction of non-zeros from which sgemm is faster

#if defined(__GNUC__) && defined(__x86_64__)
// GCC/Clang generic vectors: one body, compiled for AVX-512, AVX2 and baseline SSE2
// (target_clones picks one at load time), so the default x86-64 build still runs the product
// at the machine's vector width.
typedef float Vec16 __attribute__((vector_size(64), aligned(4)));
#define BOUNCE_VECTOR_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define BOUNCE_VECTOR_CLONES
#endif

// out[i, :] (+)= sum_k weight[k] * T[column[k], :] for the rows of a CSR matrix; T and out
// are n x kTile row-major.
BOUNCE_VECTOR_CLONES
void sparseTimesPanel(const uint64_t* rowStart, const uint32_t* column, const float* weight,
                      const float* T, uint32_t rows, bool accumulate, float* out) {
#if defined(__GNUC__) && defined(__x86_64__)
  static_assert(kTile == 32);
  for (uint32_t i = 0; i < rows; ++i) {
    Vec16 a0 = {}, a1 = {};
    for (uint64_t k = rowStart[i]; k < rowStart[i + 1]; ++k) {
      const Vec16* t = reinterpret_cast<const Vec16*>(T + size_t(column[k]) * kTile);
      const float w = weight[k];
      a0 += w * t[0];
      a1 += w * t[1];
    }
    Vec16* o = reinterpret_cast<Vec16*>(out + size_t(i) * kTile);
    o[0] = accumulate ? o[0] + a0 : a0;
    o[1] = accumulate ? o[1] + a1 : a1;
  }
#else
  for (uint32_t i = 0; i < rows; ++i) {
    float acc[kTile] = {};
    for (uint64_t k = rowStart[i]; k < rowStart[i + 1]; ++k) {
      const float* t = T + size_t(column[k]) * kTile;
      const float w = weight[k];
      for (uint32_t x = 0; x < kTile; ++x) acc[x] += w * t[x];
    }
    float* o = out + size_t(i) * kTile;
    for (uint32_t x = 0; x < kTile; ++x) o[x] = accumulate ? o[x] + acc[x] : acc[x];
  }
#endif
}

size_t panelIndex(uint32_t n, uint32_t i, uint32_t j) {
  return size_t(j / kTile) * n * kTile + size_t(i) * kTile + j % kTile;
}

// F D_c cut into column chunks: chunk q holds the entries with column in
// [q * kChunk, (q + 1) * kChunk), columns relative to the chunk start.
struct ChunkedRows {
  std::vector<uint64_t> rowStart;  // per chunk: rows + 1
  std::vector<uint32_t> column;
  std::vector<float> weight;
};

std::vector<ChunkedRows> chunkRows(const SparseMatrix& F, const std::vector<glm::vec3>& albedo, int c) {
  const uint32_t n = F.rows;
  std::vector<ChunkedRows> chunks((n + kChunk - 1) / kChunk);
  for (auto& q : chunks) q.rowStart.assign(1, 0);
  for (uint32_t i = 0; i < n; ++i) {
    for (uint64_t k = F.rowStart[i]; k < F.rowStart[i + 1]; ++k) {
      ChunkedRows& q = chunks[F.column[k] / kChunk];
      q.column.push_back(F.column[k] % kChunk);
      q.weight.push_back(F.value[k] * albedo[F.column[k]][c]);
    }
    for (auto& q : chunks) q.rowStart.push_back(q.column.size());
  }
  return chunks;
}

void addF(const SparseMatrix& F, float* panels) {
  for (uint32_t i = 0; i < F.rows; ++i)
    for (uint64_t k = F.rowStart[i]; k < F.rowStart[i + 1]; ++k)
      panels[panelIndex(F.rows, i, F.column[k])] += F.value[k];
}

void copyOutPanels(const std::vector<float>& panels, uint32_t n, std::vector<float>& out) {
  out.resize(size_t(n) * n);
  for (uint32_t j0 = 0; j0 < n; j0 += kTile) {
    const uint32_t width = std::min(kTile, n - j0);
    const float* panel = panels.data() + size_t(j0 / kTile) * n * kTile;
    for (uint32_t i = 0; i < n; ++i)
      std::memcpy(out.data() + size_t(i) * n + j0, panel + size_t(i) * kTile, width * sizeof(float));
  }
}

// T_K of channel c for every K in `wanted` (ascending, distinct), from one chain
// T_1 = F, T_{k+1} = F + F D_c T_k (= F (I + X + ... + X^k), since F X^k = (F D)^k F).
void sparseChain(Context& ctx, int c, const std::vector<int>& wanted,
                 const std::vector<std::vector<float>*>& outputs, std::vector<float>& current,
                 std::vector<float>& next) {
  const SparseMatrix& F = ctx.F;
  const uint32_t n = F.rows;
  const size_t panels = (size_t(n) + kTile - 1) / kTile, panelSize = size_t(n) * kTile;
  const std::vector<ChunkedRows> chunks = chunkRows(F, ctx.albedo, c);
  current.assign(panels * panelSize, 0.0f);
  addF(F, current.data());
  if (wanted.back() > 1) next.resize(panels * panelSize);
  size_t w = 0;
  for (int K = 1; w < wanted.size(); ++K) {
    if (K > 1) {
      tbb::parallel_for(tbb::blocked_range<size_t>(0, panels, 1), [&](const tbb::blocked_range<size_t>& r) {
        for (size_t p = r.begin(); p < r.end(); ++p) {
          if (ctx.progress.cancelled()) return;
          for (size_t q = 0; q < chunks.size(); ++q)
            sparseTimesPanel(chunks[q].rowStart.data(), chunks[q].column.data(), chunks[q].weight.data(),
                             current.data() + p * panelSize + q * kChunk * kTile, n, q > 0,
                             next.data() + p * panelSize);
        }
      });
      ctx.progress.throwIfCancelled();
      addF(F, next.data());
      current.swap(next);
      ctx.advance(1);
    }
    for (; w < wanted.size() && wanted[w] == K; ++w) copyOutPanels(current, n, *outputs[w]);
  }
}

// ---- Finite K, dense F: the same chain with sgemm ---------------------------------------------

void denseChain(Context& ctx, int c, const std::vector<int>& wanted,
                const std::vector<std::vector<float>*>& outputs, const std::vector<float>& denseF,
                std::vector<float>& current, std::vector<float>& next, std::vector<float>& FD) {
  const SparseMatrix& F = ctx.F;
  const uint32_t n = F.rows;
  current = denseF;
  if (wanted.back() > 1) {
    FD.assign(size_t(n) * n, 0.0f);
    for (uint32_t i = 0; i < n; ++i)
      for (uint64_t k = F.rowStart[i]; k < F.rowStart[i + 1]; ++k)
        FD[size_t(i) * n + F.column[k]] = F.value[k] * ctx.albedo[F.column[k]][c];
  }
  size_t w = 0;
  for (int K = 1; w < wanted.size(); ++K) {
    if (K > 1) {
      next = denseF;
      cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, int(n), int(n), int(n), 1.0f, FD.data(),
                  int(n), current.data(), int(n), 1.0f, next.data(), int(n));
      current.swap(next);
      ctx.advance(1);
    }
    for (; w < wanted.size() && wanted[w] == K; ++w) *outputs[w] = current;
  }
}

// ---- Infinite bounces: LU ---------------------------------------------------------------------

// T = F (I - X_c)^-1, i.e. T (I - X) = F. A row-major buffer read as column-major is the
// transpose, so factoring the row-major I - X gives the LU of (I - X)^T, and solving with the
// row-major F as right-hand sides gives (I - X)^-T F^T = T^T column-major = T row-major.
// (I - X)^T is diagonally dominant by columns, so partial pivoting never swaps rows.
void infiniteSolve(Context& ctx, int c, std::vector<float>& a, std::vector<float>& out) {
  const SparseMatrix& F = ctx.F;
  const uint32_t n = F.rows;
  const char* channel[3] = {"red", "green", "blue"};
  a.assign(size_t(n) * n, 0.0f);
  out.assign(size_t(n) * n, 0.0f);
  for (uint32_t i = 0; i < n; ++i) {
    a[size_t(i) * n + i] = 1.0f;
    for (uint64_t k = F.rowStart[i]; k < F.rowStart[i + 1]; ++k) {
      a[size_t(i) * n + F.column[k]] -= ctx.albedo[i][c] * F.value[k];
      out[size_t(i) * n + F.column[k]] = F.value[k];
    }
  }
  if (n == 0) return;
  const float norm1 = LAPACKE_slange(LAPACK_COL_MAJOR, '1', n, n, a.data(), n);
  std::vector<lapack_int> pivot(n);
  lapack_int info = LAPACKE_sgetrf(LAPACK_COL_MAJOR, n, n, a.data(), n, pivot.data());
  ctx.advance(1);
  float rcond = 0;
  if (info == 0) info = LAPACKE_sgecon(LAPACK_COL_MAJOR, '1', n, a.data(), n, norm1, &rcond);
  // A condition number above 1e6 leaves fp32 results with errors of several per cent: that is
  // a closed set of patches with albedo (nearly) 1, where the bounces never die out.
  bool ok = info == 0 && rcond > 1e-6f;
  if (ok) info = LAPACKE_sgetrs(LAPACK_COL_MAJOR, 'N', n, n, a.data(), n, pivot.data(), out.data(), n);
  if (info < 0) throw Error("transport: LAPACK failed with argument " + std::to_string(-info));
  // Exactly, T >= 0 (a series of non-negative terms); rounding leaves tiny negatives, which are
  // clamped. A clearly negative entry means the bounces grow (row sums times albedo above 1).
  if (ok) {
    float largest = 0;
    for (float v : out) {
      if (!std::isfinite(v)) ok = false;
      largest = std::max(largest, std::abs(v));
    }
    const float tolerance = 1e-4f * largest;
    for (float& v : out) {
      if (v < -tolerance) ok = false;
      v = std::max(v, 0.0f);
    }
  }
  if (!ok)
    throw Error("transport: the infinite-bounce system I - rho F is singular or ill-posed in the " +
                std::string(channel[c]) + " channel (condition estimate " +
                (rcond > 0 ? std::to_string(1.0 / rcond) : std::string("infinite")) +
                "): light never dies out, e.g. a closed set of patches with albedo 1; use a finite "
                "number of bounces or albedos below 1");
  ctx.advance(3);
}

}  // namespace

std::vector<DenseRGB> transportMatrices(const SparseMatrix& F, const std::vector<glm::vec3>& albedo,
                                        const std::vector<int>& bounces, unsigned jobs,
                                        const Progress& progress, TransportStats* stats) {
  const auto start = Clock::now();
  validateTransportInputs(F, albedo, "transport");
  if (bounces.empty()) throw Error("transport: no bounce count requested");
  bool infinite = false;
  for (int K : bounces)
    if (K == kInfiniteBounces)
      infinite = true;
    else if (K < 1 || K > kMaxBounces)
      throw Error("transport: bounces = " + std::to_string(K) + ", expected 1.." +
                  std::to_string(kMaxBounces) + " or infinite");
  // Distinct finite K, ascending: one chain serves them all.
  std::vector<int> wanted;
  for (int K : bounces)
    if (K != kInfiniteBounces) wanted.push_back(K);
  std::sort(wanted.begin(), wanted.end());
  wanted.erase(std::unique(wanted.begin(), wanted.end()), wanted.end());

  const uint32_t n = F.rows;
  const unsigned threads = jobs ? jobs : std::max(1u, std::thread::hardware_concurrency());
  BlasThreads blasThreads{int(threads)};
  tbb::task_arena arena{int(threads)};
  Context ctx{F, albedo, progress};
  ctx.unitsTotal = 3.0 * (wanted.empty() ? 0 : wanted.back() - 1) + (infinite ? 3.0 * 4.0 : 0.0);
  progress("transport", 0.0);
  progress.throwIfCancelled();

  auto firstIndex = [&](int K) {
    return size_t(std::find(bounces.begin(), bounces.end(), K) - bounces.begin());
  };
  std::vector<DenseRGB> result(bounces.size());
  try {
    for (auto& m : result) m.n = n;
    std::vector<float> work0, work1, work2;
    if (!wanted.empty()) {
      const bool dense = double(F.nonZeros()) > kDenseAbove * double(n) * double(n);
      std::vector<float> denseF;
      if (dense) {
        denseF.assign(size_t(n) * n, 0.0f);
        for (uint32_t i = 0; i < n; ++i)
          for (uint64_t k = F.rowStart[i]; k < F.rowStart[i + 1]; ++k)
            denseF[size_t(i) * n + F.column[k]] = F.value[k];
      }
      for (int c = 0; c < 3; ++c) {
        std::vector<std::vector<float>*> outputs;
        for (int K : wanted) outputs.push_back(&result[firstIndex(K)].channel[c]);
        if (dense)
          denseChain(ctx, c, wanted, outputs, denseF, work0, work1, work2);
        else
          arena.execute([&] { sparseChain(ctx, c, wanted, outputs, work0, work1); });
      }
    }
    if (infinite)
      for (int c = 0; c < 3; ++c)
        infiniteSolve(ctx, c, work0, result[firstIndex(kInfiniteBounces)].channel[c]);
    for (size_t i = 0; i < bounces.size(); ++i)
      if (size_t f = firstIndex(bounces[i]); f != i) result[i] = result[f];
  } catch (const std::bad_alloc&) {
    throw Error("transport: out of memory for " + std::to_string(bounces.size()) + " dense " +
                std::to_string(n) + " x " + std::to_string(n) + " RGB matrices (" +
                std::to_string(uint64_t(n) * n * 12 >> 20) + " MiB each)");
  }
  progress("transport", 1.0);
  if (stats) stats->seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

}  // namespace bounce::bake
