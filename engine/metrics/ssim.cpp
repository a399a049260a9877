// SSIM with a separable 11x11 Gaussian over the valid region (see metrics.h for the choices).
//
// The SSIM map is cut into tiles (kTileCols x kTileRows windows). A tile walks down its input
// rows once: each row is loaded as x and y, squared and multiplied into x^2, y^2 and xy, and
// the five are filtered horizontally with the 11 taps into a ring of the last 11 filtered
// rows; once 11 rows are in, the vertical taps over the ring give one row of local means and
// second moments, hence one row of SSIM. The ring of a tile (5 x 11 x 256 doubles) stays in
// the core's cache, which is what makes a 4K pair fast.
//
// Everything is accumulated in double: SSIM needs variances E[x^2] - mu^2, which lose digits
// to cancellation; in float a flat region near 1 would be off by ~1e-7 / C2 = 1e-4, while
// double keeps the map within ~1e-12 of a direct 2-D sum. The arithmetic is written on
// 4-double vectors (GCC vector extensions: two SSE2 operations on the x86-64 baseline), with
// an AVX2 clone chosen at load time where the CPU has it. Neither may use FMA (the build sets
// no -march), so the last formula keeps the identities that make identical images give
// exactly 1; a build with FMA contraction would break them, and the unit test would say so.
//
// Tiles are independent, so threads take them in any order; the tile sums are added in tile
// order afterwards, so the result does not depend on the thread count or on scheduling.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <exception>
#include <string>
#include <thread>
#include <vector>

#include "engine/error.h"
#include "engine/metrics/checks.h"
#include "engine/metrics/metrics.h"

namespace bounce::metrics {
namespace {

constexpr int kTaps = kSsimWindowSize;
constexpr int kRadius = kSsimWindowRadius;
constexpr uint32_t kTileCols = 256;  // SSIM-map columns per tile (10 extra input columns each)
constexpr uint32_t kTileRows = 128;  // SSIM-map rows per tile (10 extra input rows each)
constexpr unsigned kMaxThreads = 8;

// The five filtered quantities.
enum Quantity { kX, kY, kXX, kYY, kXY, kQuantities };

constexpr int kLanes = 4;
typedef double Vec __attribute__((vector_size(kLanes * sizeof(double))));
// load returns a 4-double vector by value; it is always inlined into code of one target
// (the clone that calls it), so the warning that this ABI differs between AVX and non-AVX
// code does not apply.
#pragma GCC diagnostic ignored "-Wpsabi"
inline Vec load(const double* p) {
  Vec v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store(double* p, const Vec& v) { std::memcpy(p, &v, sizeof v); }
constexpr uint32_t roundUp(uint32_t n) { return (n + kLanes - 1) / kLanes * kLanes; }

// Runs fn(tile) for tile in [0, count) on up to kMaxThreads threads; the first exception
// (only allocation failures are possible) is rethrown here.
template <class Fn>
void forEachTile(size_t count, size_t totalWork, Fn fn) {
  unsigned threads = std::max(1u, std::min(kMaxThreads, std::thread::hardware_concurrency()));
  if (totalWork < (size_t(1) << 17)) threads = 1;  // small: starting threads costs more
  threads = unsigned(std::min<size_t>(threads, count));
  if (threads <= 1) {
    for (size_t t = 0; t < count; ++t) fn(t);
    return;
  }
  std::atomic<size_t> next{0};
  std::vector<std::exception_ptr> errors(threads);
  std::vector<std::thread> pool;
  pool.reserve(threads);
  for (unsigned t = 0; t < threads; ++t) {
    pool.emplace_back([&, t] {
      try {
        for (size_t i; (i = next.fetch_add(1)) < count;) fn(i);
      } catch (...) {
        errors[t] = std::current_exception();
        next = count;  // the others stop at their next tile
      }
    });
  }
  for (std::thread& th : pool) th.join();
  for (std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

struct Taps {
  double w[kTaps];
};

// raw: five rows of `stride` values (a multiple of kLanes, >= n + 10): x and y of one input
// row, zero padded past the tile's input columns, then room for x^2, y^2 and xy, which this
// fills. out[q * n ...]: the five filtered, n a multiple of kLanes. The taps are symmetric,
// so each output takes 6 multiplies.
__attribute__((target_clones("avx2", "default")))
void filterRow(double* raw, uint32_t stride, uint32_t n, const Taps& taps, double* out) {
  const double* x = raw + size_t(kX) * stride;
  const double* y = raw + size_t(kY) * stride;
  for (uint32_t i = 0; i < stride; i += kLanes) {
    const Vec vx = load(x + i), vy = load(y + i);
    store(raw + size_t(kXX) * stride + i, vx * vx);
    store(raw + size_t(kYY) * stride + i, vy * vy);
    store(raw + size_t(kXY) * stride + i, vx * vy);
  }
  const double* w = taps.w;
  for (int q = 0; q < kQuantities; ++q) {
    const double* in = raw + size_t(q) * stride;
    double* o = out + size_t(q) * n;
    for (uint32_t i = 0; i < n; i += kLanes) {
      Vec acc = w[kRadius] * load(in + i + kRadius);
      for (int k = 0; k < kRadius; ++k) acc += w[k] * (load(in + i + k) + load(in + i + kTaps - 1 - k));
      store(o + i, acc);
    }
  }
}

// rows[k]: the filtered row k of the window (5 quantities of n each); acc: 5 * n scratch.
// Writes n SSIM values. The vertical taps run as streams along the rows (two rows and the
// accumulator at a time) rather than gathering 55 rows per vector, which the prefetcher
// cannot follow.
__attribute__((target_clones("avx2", "default")))
void ssimRow(const double* const* rows, uint32_t n, const Taps& taps, double c1, double c2, double* acc,
             double* ssim) {
  const double* w = taps.w;
  for (int q = 0; q < kQuantities; ++q) {
    const size_t at = size_t(q) * n;
    double* a = acc + at;
    const double* centre = rows[kRadius] + at;
    for (uint32_t i = 0; i < n; i += kLanes) store(a + i, w[kRadius] * load(centre + i));
    for (int k = 0; k < kRadius; ++k) {
      const double* lo = rows[k] + at;
      const double* hi = rows[kTaps - 1 - k] + at;
      const double wk = w[k];
      for (uint32_t i = 0; i < n; i += kLanes) store(a + i, load(a + i) + wk * (load(lo + i) + load(hi + i)));
    }
  }
  const double* mx = acc + size_t(kX) * n;
  const double* my = acc + size_t(kY) * n;
  const double* exx = acc + size_t(kXX) * n;
  const double* eyy = acc + size_t(kYY) * n;
  const double* exy = acc + size_t(kXY) * n;
  for (uint32_t i = 0; i < n; i += kLanes) {
    const Vec vx = load(mx + i), vy = load(my + i);
    // For identical inputs every term pairs bit-identical operands (x*x == x*y, and
    // 2ab == a^2 + b^2 when a == b), so numerator == denominator and SSIM is exactly 1.
    const Vec mxy = vx * vy, mxx = vx * vx, myy = vy * vy;
    const Vec sxx = load(exx + i) - mxx, syy = load(eyy + i) - myy, sxy = load(exy + i) - mxy;
    const Vec num = (2.0 * mxy + c1) * (2.0 * sxy + c2);
    const Vec den = (mxx + myy + c1) * (sxx + syy + c2);
    store(ssim + i, num / den);
  }
}

// loadRow(row, col, count, x, y) writes `count` values of input row `row` from column `col`
// of the test (x) and reference (y) channel as doubles.
template <class LoadRow>
SsimResult ssimTiles(const char* metric, LoadRow loadRow, uint32_t width, uint32_t height,
                     double dynamicRange, bool keepMap) {
  Taps taps;
  const std::array<double, kTaps> w = ssimGaussianTaps();
  std::copy(w.begin(), w.end(), taps.w);
  const double c1 = (kSsimK1 * dynamicRange) * (kSsimK1 * dynamicRange);
  const double c2 = (kSsimK2 * dynamicRange) * (kSsimK2 * dynamicRange);
  const uint32_t mapW = width - (kTaps - 1), mapH = height - (kTaps - 1);
  const uint32_t tilesX = (mapW + kTileCols - 1) / kTileCols, tilesY = (mapH + kTileRows - 1) / kTileRows;

  SsimResult result;
  result.dynamicRange = dynamicRange;
  result.mapWidth = mapW;
  result.mapHeight = mapH;
  if (keepMap) result.map.resize(size_t(mapW) * mapH);
  std::vector<double> tileSums(size_t(tilesX) * tilesY, 0.0);

  forEachTile(tileSums.size(), size_t(width) * height, [&](size_t tile) {
    const uint32_t x0 = uint32_t(tile % tilesX) * kTileCols, y0 = uint32_t(tile / tilesX) * kTileRows;
    const uint32_t cols = std::min(kTileCols, mapW - x0), rows = std::min(kTileRows, mapH - y0);
    const uint32_t n = roundUp(cols);              // filtered values per row, lane padded
    const uint32_t inCols = cols + (kTaps - 1);    // input columns this tile reads
    const uint32_t stride = roundUp(n + (kTaps - 1));  // raw row length, zero padded past inCols
    std::vector<double> raw(size_t(kQuantities) * stride, 0.0);
    std::vector<double> ring(size_t(kTaps) * kQuantities * n);
    std::vector<double> acc(size_t(kQuantities) * n), ssim(n);
    const double* window[kTaps];
    double sum = 0.0;
    for (uint32_t r = 0; r < rows + (kTaps - 1); ++r) {
      loadRow(y0 + r, x0, inCols, raw.data() + size_t(kX) * stride, raw.data() + size_t(kY) * stride);
      filterRow(raw.data(), stride, n, taps, ring.data() + size_t(r % kTaps) * kQuantities * n);
      if (r < uint32_t(kTaps - 1)) continue;
      const uint32_t out = r - (kTaps - 1);  // SSIM row of the tile: input rows out..r
      for (int k = 0; k < kTaps; ++k) window[k] = ring.data() + size_t((out + k) % kTaps) * kQuantities * n;
      ssimRow(window, n, taps, c1, c2, acc.data(), ssim.data());
      double rowSum = 0.0;
      for (uint32_t i = 0; i < cols; ++i) rowSum += ssim[i];
      sum += rowSum;
      if (keepMap) {
        float* m = result.map.data() + size_t(y0 + out) * mapW + x0;
        for (uint32_t i = 0; i < cols; ++i) m[i] = float(ssim[i]);
      }
    }
    tileSums[tile] = sum;
  });

  double total = 0.0;
  for (double s : tileSums) total += s;
  result.mean = total / (double(mapW) * double(mapH));
  // Only reachable with values some 1e7 times beyond L, where E[x^2] - mu^2 loses the whole
  // variance to rounding and a denominator can reach 0: refuse rather than return NaN/Inf.
  if (!std::isfinite(result.mean))
    throw Error(std::string(metric) + ": SSIM is not finite: values far above the dynamic range L = " +
                detail::formatNumber(dynamicRange) + "; pass a larger L");
  return result;
}

void checkDynamicRange(const char* metric, double dynamicRange) {
  // Below 1e-30, C1 = (0.01 L)^2 would approach the end of the double range.
  if (!(dynamicRange >= 1e-30) || !std::isfinite(dynamicRange))
    throw Error(std::string(metric) + ": dynamic range L must be a finite number >= 1e-30, got " +
                detail::formatNumber(dynamicRange));
}

}  // namespace

std::array<double, kSsimWindowSize> ssimGaussianTaps() {
  std::array<double, kSsimWindowSize> w{};
  double sum = 0.0;
  for (int i = 0; i < kSsimWindowSize; ++i) {
    const double d = i - kSsimWindowRadius;
    w[i] = std::exp(-d * d / (2.0 * kSsimSigma * kSsimSigma));
    sum += w[i];
  }
  for (double& v : w) v /= sum;
  return w;
}

SsimResult ssimPlane(std::span<const float> test, std::span<const float> reference, uint32_t width,
                     uint32_t height, double dynamicRange, bool keepMap) {
  const char* metric = "SSIM";
  detail::checkPlane(metric, "test", test, width, height);
  detail::checkPlane(metric, "reference", reference, width, height);
  detail::checkSsimSize(metric, width, height);
  checkDynamicRange(metric, dynamicRange);
  return ssimTiles(
      metric, [&](uint32_t r, uint32_t col, uint32_t count, double* x, double* y) {
        const size_t row = size_t(r) * width + col;
        for (uint32_t i = 0; i < count; ++i) {
          x[i] = test[row + i];
          y[i] = reference[row + i];
        }
      },
      width, height, dynamicRange, keepMap);
}

SsimResult ssimDisplay(const image::ImageRGBA8& test, const image::ImageRGBA8& reference, bool keepMap) {
  const char* metric = "SSIM (display)";
  detail::checkPair(metric, test, reference);
  detail::checkSsimSize(metric, test.width, test.height);
  const uint32_t width = test.width;
  // k / 255 for every 8-bit value: the same doubles as dividing, without a division each.
  double unit[256];
  for (int k = 0; k < 256; ++k) unit[k] = k / 255.0;
  SsimResult result;
  for (int c = 0; c < 3; ++c) {
    SsimResult channel = ssimTiles(
        metric, [&](uint32_t r, uint32_t col, uint32_t count, double* x, double* y) {
          const uint8_t* a = test.pixels.data() + (size_t(r) * width + col) * 4 + c;
          const uint8_t* b = reference.pixels.data() + (size_t(r) * width + col) * 4 + c;
          for (uint32_t i = 0; i < count; ++i) {
            x[i] = unit[a[i * 4]];
            y[i] = unit[b[i * 4]];
          }
        },
        width, test.height, 1.0, keepMap);
    if (c == 0) {
      result = std::move(channel);
    } else {
      result.mean += channel.mean;
      for (size_t i = 0; i < result.map.size(); ++i) result.map[i] += channel.map[i];
    }
  }
  // Mean of the three channel means; dividing the sum of three 1.0s by 3 stays exactly 1.
  result.mean /= 3.0;
  for (float& v : result.map) v /= 3.0f;
  return result;
}

SsimResult ssimDisplayLuma(const image::ImageRGBA8& test, const image::ImageRGBA8& reference, bool keepMap) {
  const char* metric = "SSIM (display luma)";
  detail::checkPair(metric, test, reference);
  detail::checkSsimSize(metric, test.width, test.height);
  const uint32_t width = test.width;
  auto luma = [](const uint8_t* p) { return linearLuminance(p[0], p[1], p[2]) / 255.0; };
  return ssimTiles(
      metric, [&](uint32_t r, uint32_t col, uint32_t count, double* x, double* y) {
        const uint8_t* a = test.pixels.data() + (size_t(r) * width + col) * 4;
        const uint8_t* b = reference.pixels.data() + (size_t(r) * width + col) * 4;
        for (uint32_t i = 0; i < count; ++i) {
          x[i] = luma(a + i * 4);
          y[i] = luma(b + i * 4);
        }
      },
      width, test.height, 1.0, keepMap);
}

double linearLuminanceDynamicRange(const image::ImageRGBA32F& reference) {
  detail::checkImage("SSIM (linear luminance) dynamic range", "reference", reference);
  const size_t n = reference.pixelCount();
  std::vector<float> y(n);
  const float* p = reference.pixels.data();
  for (size_t i = 0; i < n; ++i) y[i] = float(linearLuminance(p[i * 4], p[i * 4 + 1], p[i * 4 + 2]));
  // Nearest rank: the smallest value with at least 99.9% of the pixels at or below it.
  const size_t rank = size_t(std::ceil(0.999 * double(n)));
  const size_t index = std::min(n - 1, rank == 0 ? 0 : rank - 1);
  std::nth_element(y.begin(), y.begin() + ptrdiff_t(index), y.end());
  double range = y[index];
  if (!(range > 0.0)) range = *std::max_element(y.begin() + ptrdiff_t(index), y.end());
  if (!(range > 0.0)) range = 1.0;
  return range;
}

SsimResult ssimLinearLuminance(const image::ImageRGBA32F& test, const image::ImageRGBA32F& reference,
                               double dynamicRange, bool keepMap) {
  const char* metric = "SSIM (linear luminance)";
  detail::checkPair(metric, test, reference);
  detail::checkSsimSize(metric, test.width, test.height);
  if (dynamicRange <= 0.0) {
    dynamicRange = linearLuminanceDynamicRange(reference);
  } else {
    checkDynamicRange(metric, dynamicRange);
  }
  const uint32_t width = test.width;
  return ssimTiles(
      metric, [&](uint32_t r, uint32_t col, uint32_t count, double* x, double* y) {
        const float* a = test.pixels.data() + (size_t(r) * width + col) * 4;
        const float* b = reference.pixels.data() + (size_t(r) * width + col) * 4;
        for (uint32_t i = 0; i < count; ++i) {
          x[i] = linearLuminance(a[i * 4], a[i * 4 + 1], a[i * 4 + 2]);
          y[i] = linearLuminance(b[i * 4], b[i * 4 + 1], b[i * 4 + 2]);
        }
      },
      width, test.height, dynamicRange, keepMap);
}

}  // namespace bounce::metrics
