// Image metrics (engine/metrics): SSIM against hand-computed values and a direct 2-D
// implementation, PSNR, relative MSE, the false-colour error image and the input checks.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "engine/error.h"
#include "engine/metrics/metrics.h"

using namespace bounce;
using namespace bounce::metrics;
using image::ImageRGBA32F;
using image::ImageRGBA8;

namespace {

std::vector<float> noisePlane(uint32_t w, uint32_t h, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<float> p(size_t(w) * h);
  for (float& v : p) v = u(rng);
  return p;
}

ImageRGBA8 noiseRgba8(uint32_t w, uint32_t h, uint32_t seed) {
  std::mt19937 rng(seed);
  ImageRGBA8 img(w, h);
  for (uint8_t& v : img.pixels) v = uint8_t(rng() % 256);
  return img;
}

ImageRGBA8 flatRgba8(uint32_t w, uint32_t h, uint8_t r, uint8_t g, uint8_t b) {
  ImageRGBA8 img(w, h);
  for (size_t i = 0; i < img.pixelCount(); ++i) {
    img.pixels[i * 4 + 0] = r;
    img.pixels[i * 4 + 1] = g;
    img.pixels[i * 4 + 2] = b;
    img.pixels[i * 4 + 3] = 255;
  }
  return img;
}

ImageRGBA32F flatRgba32f(uint32_t w, uint32_t h, float r, float g, float b) {
  ImageRGBA32F img(w, h);
  for (size_t i = 0; i < img.pixelCount(); ++i) {
    img.pixels[i * 4 + 0] = r;
    img.pixels[i * 4 + 1] = g;
    img.pixels[i * 4 + 2] = b;
    img.pixels[i * 4 + 3] = 1.0f;
  }
  return img;
}

ImageRGBA32F noiseRgba32f(uint32_t w, uint32_t h, uint32_t seed, float scale) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, scale);
  ImageRGBA32F img(w, h);
  for (float& v : img.pixels) v = u(rng);
  return img;
}

// The reference: SSIM straight from the paper's definition, no separability, with the 2-D
// Gaussian built and normalised in 2-D, and the (co)variances as weighted sums of products
// of deviations from the mean (two-pass) rather than E[x^2] - mu^2. Returns the map.
std::vector<double> directSsimMap(const std::vector<double>& x, const std::vector<double>& y, uint32_t w,
                                  uint32_t h, double L) {
  double g[11][11], gsum = 0.0;
  for (int j = 0; j < 11; ++j)
    for (int i = 0; i < 11; ++i) gsum += g[j][i] = std::exp(-((i - 5) * (i - 5) + (j - 5) * (j - 5)) / 4.5);
  for (auto& row : g)
    for (double& v : row) v /= gsum;
  const double c1 = (0.01 * L) * (0.01 * L), c2 = (0.03 * L) * (0.03 * L);
  std::vector<double> map;
  for (uint32_t oy = 0; oy + 10 < h; ++oy) {
    for (uint32_t ox = 0; ox + 10 < w; ++ox) {
      double mx = 0, my = 0;
      for (int j = 0; j < 11; ++j)
        for (int i = 0; i < 11; ++i) {
          const size_t k = size_t(oy + j) * w + ox + i;
          mx += g[j][i] * x[k];
          my += g[j][i] * y[k];
        }
      double sxx = 0, syy = 0, sxy = 0;
      for (int j = 0; j < 11; ++j)
        for (int i = 0; i < 11; ++i) {
          const size_t k = size_t(oy + j) * w + ox + i;
          sxx += g[j][i] * (x[k] - mx) * (x[k] - mx);
          syy += g[j][i] * (y[k] - my) * (y[k] - my);
          sxy += g[j][i] * (x[k] - mx) * (y[k] - my);
        }
      map.push_back((2 * mx * my + c1) * (2 * sxy + c2) / ((mx * mx + my * my + c1) * (sxx + syy + c2)));
    }
  }
  return map;
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return s / double(v.size());
}

std::vector<double> toDouble(const std::vector<float>& v) { return {v.begin(), v.end()}; }

// Channel c of an 8-bit image as values / 255.
std::vector<double> channel(const ImageRGBA8& img, int c) {
  std::vector<double> out(img.pixelCount());
  for (size_t i = 0; i < out.size(); ++i) out[i] = img.pixels[i * 4 + c] / 255.0;
  return out;
}

template <class Fn>
std::string errorOf(Fn fn) {
  try {
    fn();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(MetricsSsim, GaussianWindowIsNormalisedAndShaped) {
  const auto w = ssimGaussianTaps();
  double sum = 0, sum2d = 0;
  for (double a : w) {
    sum += a;
    for (double b : w) sum2d += a * b;
  }
  EXPECT_NEAR(sum, 1.0, 1e-15);
  EXPECT_NEAR(sum2d, 1.0, 1e-15);
  for (int i = 0; i < 5; ++i) {
    EXPECT_DOUBLE_EQ(w[i], w[10 - i]);
    EXPECT_LT(w[i], w[i + 1]);
  }
  // sigma 1.5: neighbouring taps differ by exp((2d+1) / (2 sigma^2)).
  EXPECT_NEAR(w[5] / w[4], std::exp(1.0 / 4.5), 1e-14);
  EXPECT_NEAR(w[5] / w[0], std::exp(25.0 / 4.5), 1e-11);
  // Centre tap of the normalised Gaussian: 1 / sum_d exp(-d^2 / 4.5).
  double z = 0;
  for (int d = -5; d <= 5; ++d) z += std::exp(-d * d / 4.5);
  EXPECT_NEAR(w[5], 1.0 / z, 1e-15);
  EXPECT_NEAR(w[5], 0.2660, 1e-4);  // the familiar value for sigma 1.5
}

TEST(MetricsSsim, IdenticalImagesGiveExactlyOne) {
  const ImageRGBA8 a = noiseRgba8(37, 29, 1);
  SsimResult d = ssimDisplay(a, a, true);
  EXPECT_EQ(d.mean, 1.0);
  EXPECT_EQ(d.mapWidth, 27u);
  EXPECT_EQ(d.mapHeight, 19u);
  ASSERT_EQ(d.map.size(), 27u * 19u);
  for (float v : d.map) ASSERT_EQ(v, 1.0f);
  EXPECT_EQ(ssimDisplayLuma(a, a).mean, 1.0);
  const ImageRGBA32F f = noiseRgba32f(40, 33, 2, 5.0f);
  EXPECT_EQ(ssimLinearLuminance(f, f).mean, 1.0);
  EXPECT_EQ(ssimLinearLuminance(f, f, 0.37).mean, 1.0);
  const std::vector<float> p = noisePlane(300, 200, 3);  // several bands, threaded
  EXPECT_EQ(ssimPlane(p, p, 300, 200, 1.0).mean, 1.0);
  // Flat images, where the variances are exactly zero.
  const ImageRGBA8 flat = flatRgba8(20, 20, 9, 200, 255);
  EXPECT_EQ(ssimDisplay(flat, flat).mean, 1.0);
}

TEST(MetricsSsim, FlatOffsetIsTheLuminanceTerm) {
  // Constant images: zero variances, so the contrast-structure term is C2 / C2 = 1 and SSIM
  // is (2 mu_x mu_y + C1) / (mu_x^2 + mu_y^2 + C1) everywhere.
  auto luminanceTerm = [](double a, double b, double L) {
    const double c1 = (0.01 * L) * (0.01 * L);
    return (2 * a * b + c1) / (a * a + b * b + c1);
  };
  const uint32_t w = 24, h = 17;
  std::vector<float> x(size_t(w) * h, 0.3f), y(size_t(w) * h, 0.5f);
  SsimResult s = ssimPlane(x, y, w, h, 1.0, true);
  const double expected = luminanceTerm(0.3f, 0.5f, 1.0);
  EXPECT_NEAR(expected, 0.882388, 1e-5);  // 0.3001 / 0.3401, by hand
  EXPECT_NEAR(s.mean, expected, 1e-6);
  for (float v : s.map) ASSERT_NEAR(v, expected, 1e-6);

  // Display: R, G, B offsets differ per channel; the result is the mean of three terms.
  const ImageRGBA8 a = flatRgba8(15, 12, 100, 10, 250), b = flatRgba8(15, 12, 140, 30, 250);
  const double rgb =
      (luminanceTerm(100 / 255.0, 140 / 255.0, 1) + luminanceTerm(10 / 255.0, 30 / 255.0, 1) + 1.0) / 3.0;
  EXPECT_NEAR(ssimDisplay(a, b).mean, rgb, 1e-6);
  const double ya = (0.2126 * 100 + 0.7152 * 10 + 0.0722 * 250) / 255.0;
  const double yb = (0.2126 * 140 + 0.7152 * 30 + 0.0722 * 250) / 255.0;
  EXPECT_NEAR(ssimDisplayLuma(a, b).mean, luminanceTerm(ya, yb, 1), 1e-6);

  // Linear luminance with an explicit L and with the default (the reference's luminance).
  const ImageRGBA32F fa = flatRgba32f(13, 13, 2.0f, 2.0f, 2.0f), fb = flatRgba32f(13, 13, 4.0f, 1.0f, 0.5f);
  const double lb = 0.2126 * 4.0 + 0.7152 * 1.0 + 0.0722 * 0.5;
  EXPECT_NEAR(ssimLinearLuminance(fa, fb, 10.0).mean, luminanceTerm(2.0, lb, 10.0), 1e-6);
  SsimResult auto_ = ssimLinearLuminance(fa, fb);
  EXPECT_NEAR(auto_.dynamicRange, lb, 1e-6);
  EXPECT_NEAR(auto_.mean, luminanceTerm(2.0, lb, lb), 1e-6);
}

TEST(MetricsSsim, ContrastReductionLowersSsimMonotonically) {
  const uint32_t w = 64, h = 48;
  const std::vector<float> x = noisePlane(w, h, 7);
  double previous = 1.0;
  for (double s : {0.9, 0.75, 0.5, 0.3, 0.1}) {
    std::vector<float> y(x.size());
    for (size_t i = 0; i < x.size(); ++i) y[i] = float(0.5 + s * (x[i] - 0.5));
    const double v = ssimPlane(y, x, w, h, 1.0).mean;
    EXPECT_LT(v, previous) << "contrast " << s;
    EXPECT_GT(v, 0.0);
    previous = v;
  }
  EXPECT_LT(previous, 0.5);  // a tenth of the contrast is far from the reference
}

TEST(MetricsSsim, IsSymmetric) {
  const ImageRGBA8 a = noiseRgba8(50, 40, 11), b = noiseRgba8(50, 40, 12);
  EXPECT_EQ(ssimDisplay(a, b).mean, ssimDisplay(b, a).mean);
  EXPECT_EQ(ssimDisplayLuma(a, b).mean, ssimDisplayLuma(b, a).mean);
  const ImageRGBA32F fa = noiseRgba32f(30, 30, 13, 2.0f), fb = noiseRgba32f(30, 30, 14, 2.0f);
  EXPECT_EQ(ssimLinearLuminance(fa, fb, 2.0).mean, ssimLinearLuminance(fb, fa, 2.0).mean);
  // Unrelated noise is dissimilar: SSIM near 0.
  EXPECT_LT(std::abs(ssimDisplay(a, b).mean), 0.1);
}

TEST(MetricsSsim, MatchesDirectTwoDimensionalImplementation) {
  // Correlated pair (reference plus noise) so SSIM is mid-range, not ~0 or ~1.
  const uint32_t w = 23, h = 19;
  const std::vector<float> x = noisePlane(w, h, 21), n = noisePlane(w, h, 22);
  std::vector<float> y(x.size());
  for (size_t i = 0; i < x.size(); ++i) y[i] = 0.8f * x[i] + 0.5f * n[i];
  for (double L : {1.0, 2.5}) {
    SsimResult s = ssimPlane(x, y, w, h, L, true);
    const std::vector<double> ref = directSsimMap(toDouble(x), toDouble(y), w, h, L);
    ASSERT_EQ(s.map.size(), ref.size());
    for (size_t i = 0; i < ref.size(); ++i) ASSERT_NEAR(s.map[i], ref[i], 1e-6) << i;
    EXPECT_NEAR(s.mean, mean(ref), 1e-12);
    EXPECT_GT(s.mean, 0.3);
    EXPECT_LT(s.mean, 0.95);
  }
  // Display RGB: the mean of three channels, each against the direct implementation.
  const ImageRGBA8 a = noiseRgba8(21, 16, 23);
  ImageRGBA8 b = a;
  std::mt19937 rng(24);
  for (uint8_t& v : b.pixels) v = uint8_t(std::clamp(int(v) + int(rng() % 61) - 30, 0, 255));
  double expected = 0;
  for (int c = 0; c < 3; ++c) expected += mean(directSsimMap(channel(a, c), channel(b, c), 21, 16, 1.0)) / 3;
  EXPECT_NEAR(ssimDisplay(a, b).mean, expected, 1e-12);
}

TEST(MetricsSsim, TilesAndThreadsMatchDirectImplementation) {
  // 600x240: a 3x2 grid of tiles of 256x128 SSIM windows, partial ones at the right and the
  // bottom, and enough pixels (> 2^17) for the threaded path.
  const uint32_t w = 600, h = 240;
  const std::vector<float> x = noisePlane(w, h, 31), n = noisePlane(w, h, 32);
  std::vector<float> y(x.size());
  for (size_t i = 0; i < x.size(); ++i) y[i] = 3.0f * x[i] + 1.5f * n[i];
  SsimResult s = ssimPlane(x, y, w, h, 4.0, true);
  const std::vector<double> ref = directSsimMap(toDouble(x), toDouble(y), w, h, 4.0);
  ASSERT_EQ(s.map.size(), ref.size());
  double worst = 0;
  for (size_t i = 0; i < ref.size(); ++i) worst = std::max(worst, std::abs(s.map[i] - ref[i]));
  EXPECT_LT(worst, 1e-6);
  EXPECT_NEAR(s.mean, mean(ref), 1e-12);
}

TEST(MetricsSsim, SmallestImageIsOneWindow) {
  const std::vector<float> x = noisePlane(11, 11, 41), y = noisePlane(11, 11, 42);
  SsimResult s = ssimPlane(x, y, 11, 11, 1.0, true);
  EXPECT_EQ(s.mapWidth, 1u);
  EXPECT_EQ(s.mapHeight, 1u);
  EXPECT_NEAR(s.mean, directSsimMap(toDouble(x), toDouble(y), 11, 11, 1.0)[0], 1e-9);
}

TEST(MetricsSsim, LinearDynamicRangeIsThe999thPercentile) {
  // 100x100 = 10000 pixels: the nearest-rank 99.9th percentile is the 9990th value, so up to
  // 10 outliers are ignored and 11 are not.
  ImageRGBA32F img = flatRgba32f(100, 100, 1.0f, 1.0f, 1.0f);
  for (int i = 0; i < 10; ++i) img.at(i * 7, 3 * i)[1] = 1000.0f;
  const double y = 0.2126 + 0.7152 + 0.0722;
  EXPECT_NEAR(linearLuminanceDynamicRange(img), y, 1e-6);
  img.at(99, 99)[1] = 1000.0f;
  EXPECT_NEAR(linearLuminanceDynamicRange(img), 0.2126 + 0.7152 * 1000 + 0.0722, 1e-3);
  // A ramp: luminance i / 10000 * Y0 for pixel i; the 9990th value is index 9989.
  ImageRGBA32F ramp(100, 100);
  for (size_t i = 0; i < ramp.pixelCount(); ++i)
    for (int c = 0; c < 3; ++c) ramp.pixels[i * 4 + c] = float(i) / 10000.0f;
  EXPECT_NEAR(linearLuminanceDynamicRange(ramp), 0.9989, 1e-6);
  // Black but for one light pixel: the percentile is 0, so the maximum is used.
  ImageRGBA32F dark(100, 100);
  dark.at(50, 50)[0] = 8.0f;
  EXPECT_NEAR(linearLuminanceDynamicRange(dark), 0.2126 * 8, 1e-6);
  // All black: L = 1, and SSIM is defined (no 0 / 0).
  ImageRGBA32F black(20, 20);
  EXPECT_EQ(linearLuminanceDynamicRange(black), 1.0);
  EXPECT_EQ(ssimLinearLuminance(black, black).mean, 1.0);
}

TEST(MetricsPsnr, IdenticalImagesAreInfiniteAndCappedForJson) {
  const ImageRGBA8 a = noiseRgba8(8, 8, 51);
  EXPECT_EQ(mseDisplay(a, a), 0.0);
  const double p = psnrDisplay(a, a);
  EXPECT_TRUE(std::isinf(p) && p > 0);
  EXPECT_EQ(psnrForJson(p), kPsnrJsonCapDb);
  EXPECT_EQ(psnrForJson(42.5), 42.5);
}

TEST(MetricsPsnr, KnownMseGivesTextbookPsnr) {
  // 16x8 pixels: R off by 3 everywhere, G off by -7 in one pixel of four, B and alpha exact
  // except alpha differs everywhere (ignored). MSE = (9 * 128 + 49 * 32) / (3 * 128).
  ImageRGBA8 ref = flatRgba8(16, 8, 100, 50, 20), test = ref;
  for (size_t i = 0; i < test.pixelCount(); ++i) {
    test.pixels[i * 4 + 0] = 103;
    if (i % 4 == 0) test.pixels[i * 4 + 1] = 43;
    test.pixels[i * 4 + 3] = 0;
  }
  const double mse = (9.0 * 128 + 49.0 * 32) / (3.0 * 128);
  EXPECT_DOUBLE_EQ(mseDisplay(test, ref), mse);
  EXPECT_NEAR(psnrDisplay(test, ref), 10 * std::log10(255.0 * 255.0 / mse), 1e-9);
  EXPECT_NEAR(psnrDisplay(test, ref), 39.6284, 1e-4);  // by hand: 10 log10(65025 / 7.0833)
  EXPECT_EQ(psnrDisplay(test, ref), psnrDisplay(ref, test));
  // Black against white: MSE 255^2, PSNR 0 dB.
  EXPECT_NEAR(psnrDisplay(flatRgba8(4, 4, 0, 0, 0), flatRgba8(4, 4, 255, 255, 255)), 0.0, 1e-12);
}

TEST(MetricsRelativeMse, ScaledReferenceIsAnalytic) {
  // a = b (1 + k): (a - b)^2 / (b^2 + eps) = k^2 b^2 / (b^2 + eps) per channel. Values chosen
  // exactly representable in float so the comparison can be tight.
  const float b[3] = {0.0625f, 0.5f, 4.0f};
  const double k = 0.25;
  const ImageRGBA32F ref = flatRgba32f(9, 5, b[0], b[1], b[2]);
  const ImageRGBA32F test =
      flatRgba32f(9, 5, float(b[0] * (1 + k)), float(b[1] * (1 + k)), float(b[2] * (1 + k)));
  double expected = 0;
  for (float v : b) expected += k * k * v * v / (double(v) * v + 1e-2) / 3;
  EXPECT_NEAR(relativeMse(test, ref), expected, 1e-14);
  EXPECT_NEAR(expected, (0.0175562 + 0.0600962 + 0.0624610) / 3, 1e-6);  // by hand
  // Not symmetric: the reference sets the denominator.
  EXPECT_GT(std::abs(relativeMse(ref, test) - expected), 1e-4);
  EXPECT_EQ(relativeMse(ref, ref), 0.0);
  // A different epsilon.
  EXPECT_NEAR(relativeMse(test, ref, 1.0), (k * k * (0.0625 * 0.0625 / (0.0625 * 0.0625 + 1) +
                                                     0.25 / 1.25 + 16.0 / 17.0)) / 3, 1e-14);
}

TEST(MetricsErrorImage, IdenticalImagesAreTheZeroColour) {
  const ImageRGBA32F a = noiseRgba32f(17, 9, 61, 3.0f);
  const ImageRGBA8 e = relativeErrorImage(a, a, 0.5);
  ASSERT_EQ(e.width, 17u);
  ASSERT_EQ(e.height, 9u);
  for (size_t i = 0; i < e.pixelCount(); ++i) {
    ASSERT_EQ(e.pixels[i * 4 + 0], kColourMapZero[0]);
    ASSERT_EQ(e.pixels[i * 4 + 1], kColourMapZero[1]);
    ASSERT_EQ(e.pixels[i * 4 + 2], kColourMapZero[2]);
    ASSERT_EQ(e.pixels[i * 4 + 3], 255);
  }
}

TEST(MetricsErrorImage, KnownErrorsMapToKnownColours) {
  // Reference luminance 1 (grey 1); error |Ya - 1| / (1 + 0.01) at max 1.
  ImageRGBA32F ref = flatRgba32f(3, 1, 1.0f, 1.0f, 1.0f);
  ImageRGBA32F test = ref;
  auto grey = [&](uint32_t x, float v) {
    for (int c = 0; c < 3; ++c) test.at(x, 0)[c] = v;
  };
  grey(0, 1.505f);  // error 0.5: the middle stop of the map
  grey(1, 0.0f);    // error 1 / 1.01: just below the brightest
  grey(2, 9.0f);    // error 7.9: clamped to the brightest
  const ImageRGBA8 e = relativeErrorImage(test, ref, 1.0);
  const auto mid = colourMap(0.5), top = colourMap(1.0);
  EXPECT_EQ(mid, (std::array<uint8_t, 3>{165, 44, 96}));
  EXPECT_EQ(top, (std::array<uint8_t, 3>{252, 255, 164}));
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(e.at(0, 0)[c], mid[c]);
    EXPECT_EQ(e.at(2, 0)[c], top[c]);
    EXPECT_EQ(e.at(1, 0)[c], colourMap(1.0 / 1.01)[c]);
  }
  // A larger maxError darkens the same error: error 0.5 at max 4 is colourMap(0.125).
  EXPECT_EQ(relativeErrorImage(test, ref, 4.0).at(0, 0)[0], colourMap(0.125)[0]);
  EXPECT_EQ(colourMap(0.125), (std::array<uint8_t, 3>{27, 12, 65}));
}

TEST(MetricsErrorImage, ColourMapIsOrderedAndClamped) {
  EXPECT_EQ(colourMap(0.0), kColourMapZero);
  EXPECT_EQ(colourMap(-3.0), kColourMapZero);
  EXPECT_EQ(colourMap(std::numeric_limits<double>::quiet_NaN()), kColourMapZero);
  EXPECT_EQ(colourMap(7.0), colourMap(1.0));
  EXPECT_EQ(colourMap(std::numeric_limits<double>::infinity()), colourMap(1.0));
  // Lightness (luma of the encoded colour) rises strictly along the map.
  auto luma = [](std::array<uint8_t, 3> c) { return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]; };
  double previous = -1;
  for (int i = 0; i <= 64; ++i) {
    const double l = luma(colourMap(i / 64.0));
    EXPECT_GT(l, previous) << i;
    previous = l;
  }
  EXPECT_LT(luma(colourMap(0.0)), 1.0);
  EXPECT_GT(luma(colourMap(1.0)), 240.0);
  // The legend runs from the zero colour to the brightest, the same in every row.
  const ImageRGBA8 bar = colourBarLegend(256, 4);
  for (uint32_t y = 0; y < 4; ++y)
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(bar.at(0, y)[c], kColourMapZero[c]);
      EXPECT_EQ(bar.at(255, y)[c], colourMap(1.0)[c]);
      EXPECT_EQ(bar.at(128, y)[c], colourMap(128.0 / 255)[c]);
    }
  // falseColourImage of 1 - SSIM.
  const std::vector<float> v = {0.0f, 0.25f, 0.5f, 1.0f};
  const ImageRGBA8 fc = falseColourImage(v, 2, 2, 0.5);
  EXPECT_EQ(fc.at(0, 0)[0], kColourMapZero[0]);
  EXPECT_EQ(fc.at(1, 0)[0], colourMap(0.5)[0]);
  EXPECT_EQ(fc.at(0, 1)[1], colourMap(1.0)[1]);
  EXPECT_EQ(fc.at(1, 1)[2], colourMap(1.0)[2]);
}

TEST(MetricsErrors, SizesAreChecked) {
  const ImageRGBA8 a = noiseRgba8(64, 48, 1), b = noiseRgba8(64, 50, 2), empty;
  const std::string diff = errorOf([&] { ssimDisplay(a, b); });
  EXPECT_NE(diff.find("SSIM (display)"), std::string::npos) << diff;
  EXPECT_NE(diff.find("64x48"), std::string::npos) << diff;
  EXPECT_NE(diff.find("64x50"), std::string::npos) << diff;
  EXPECT_NE(errorOf([&] { ssimDisplayLuma(a, b); }).find("64x50"), std::string::npos);
  EXPECT_NE(errorOf([&] { psnrDisplay(a, b); }).find("64x50"), std::string::npos);
  EXPECT_NE(errorOf([&] { ssimDisplay(empty, empty); }).find("empty (0x0)"), std::string::npos);
  EXPECT_NE(errorOf([&] { psnrDisplay(empty, a); }).find("test image is empty"), std::string::npos);
  const ImageRGBA8 tiny = noiseRgba8(10, 30, 3);
  const std::string small = errorOf([&] { ssimDisplay(tiny, tiny); });
  EXPECT_NE(small.find("10x30"), std::string::npos) << small;
  EXPECT_NE(small.find("11x11"), std::string::npos) << small;
  // PSNR has no window: a 1x1 pair is fine.
  EXPECT_EQ(psnrDisplay(noiseRgba8(1, 1, 4), noiseRgba8(1, 1, 4)), std::numeric_limits<double>::infinity());
  ImageRGBA8 broken = a;
  broken.pixels.pop_back();
  EXPECT_NE(errorOf([&] { ssimDisplay(broken, a); }).find("expected 12288"), std::string::npos);

  const ImageRGBA32F fa(30, 20), fb(20, 30), femp;
  EXPECT_NE(errorOf([&] { ssimLinearLuminance(fa, fb); }).find("reference 20x30"), std::string::npos);
  EXPECT_NE(errorOf([&] { relativeMse(fa, fb); }).find("test 30x20"), std::string::npos);
  EXPECT_NE(errorOf([&] { relativeErrorImage(fa, fb, 1.0); }).find("differ in size"), std::string::npos);
  EXPECT_NE(errorOf([&] { relativeMse(femp, femp); }).find("empty"), std::string::npos);
  EXPECT_NE(errorOf([&] { linearLuminanceDynamicRange(femp); }).find("empty"), std::string::npos);
  const ImageRGBA32F ftiny(11, 10);
  EXPECT_NE(errorOf([&] { ssimLinearLuminance(ftiny, ftiny); }).find("11x10"), std::string::npos);
  const std::vector<float> plane(100);
  EXPECT_NE(errorOf([&] { ssimPlane(plane, plane, 10, 10, 1.0); }).find("10x10"), std::string::npos);
  EXPECT_NE(errorOf([&] { ssimPlane(plane, plane, 20, 10, 1.0); }).find("expected 20x10"), std::string::npos);
}

TEST(MetricsErrors, NonFiniteValuesNameTheFirstBadPixel) {
  ImageRGBA32F good = noiseRgba32f(20, 15, 5, 1.0f), bad = good;
  bad.at(7, 4)[1] = std::numeric_limits<float>::quiet_NaN();
  bad.at(2, 9)[0] = std::numeric_limits<float>::infinity();  // later in row-major order
  const std::string s = errorOf([&] { ssimLinearLuminance(bad, good); });
  EXPECT_NE(s.find("test image pixel (7, 4)"), std::string::npos) << s;
  EXPECT_NE(s.find("G = nan"), std::string::npos) << s;
  const std::string r = errorOf([&] { relativeMse(good, bad); });
  EXPECT_NE(r.find("relative MSE: reference image pixel (7, 4)"), std::string::npos) << r;
  ImageRGBA32F inf = good;
  inf.at(19, 14)[2] = -std::numeric_limits<float>::infinity();
  const std::string e = errorOf([&] { relativeErrorImage(inf, good, 1.0); });
  EXPECT_NE(e.find("(19, 14)"), std::string::npos) << e;
  EXPECT_NE(e.find("B = -inf"), std::string::npos) << e;
  EXPECT_NE(errorOf([&] { linearLuminanceDynamicRange(inf); }).find("(19, 14)"), std::string::npos);
  // NaN in alpha is ignored: alpha is not part of any metric.
  ImageRGBA32F alpha = good;
  alpha.at(0, 0)[3] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(ssimLinearLuminance(alpha, good).mean, 1.0);
  std::vector<float> plane(144, 0.5f);
  plane[13] = std::numeric_limits<float>::quiet_NaN();
  const std::vector<float> fine(144, 0.5f);
  EXPECT_NE(errorOf([&] { ssimPlane(fine, plane, 12, 12, 1.0); }).find("reference plane pixel (1, 1)"),
            std::string::npos);
}

TEST(MetricsErrors, BadParametersAreChecked) {
  const ImageRGBA32F a = noiseRgba32f(16, 16, 6, 1.0f);
  const std::vector<float> p(256, 0.5f);
  EXPECT_NE(errorOf([&] { ssimPlane(p, p, 16, 16, 0.0); }).find("dynamic range"), std::string::npos);
  EXPECT_NE(errorOf([&] { ssimPlane(p, p, 16, 16, 1e-40); }).find("got 1e-40"), std::string::npos);
  EXPECT_NE(errorOf([&] { ssimLinearLuminance(a, a, std::nan("")); }).find("dynamic range"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { relativeErrorImage(a, a, 0.0); }).find("maxError"), std::string::npos);
  EXPECT_NE(errorOf([&] { relativeErrorImage(a, a, INFINITY); }).find("maxError"), std::string::npos);
  EXPECT_NE(errorOf([&] { relativeMse(a, a, -1.0); }).find("epsilon"), std::string::npos);
  EXPECT_NE(errorOf([&] { colourBarLegend(0, 4); }).find("0x4"), std::string::npos);
  EXPECT_NE(errorOf([&] { falseColourImage(p, 16, 15, 1.0); }).find("256 values"), std::string::npos);
}

// Timing of a 3840x2160 pair (not run by default: --gtest_also_run_disabled_tests).
TEST(MetricsSsim, DISABLED_Timing4K) {
  const ImageRGBA8 a = noiseRgba8(3840, 2160, 71);
  ImageRGBA8 b = a;
  for (size_t i = 0; i < b.pixels.size(); i += 7) b.pixels[i] = uint8_t(b.pixels[i] ^ 0x11);
  const ImageRGBA32F fa = noiseRgba32f(3840, 2160, 72, 2.0f), fb = noiseRgba32f(3840, 2160, 73, 2.0f);
  auto time = [](const char* name, auto fn) {
    const auto t0 = std::chrono::steady_clock::now();
    const double v = fn();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%-28s %8.3f s  (value %.6f)\n", name, s, v);
  };
  time("ssimDisplay (RGB)", [&] { return ssimDisplay(a, b).mean; });
  time("ssimDisplay (RGB, map)", [&] { return ssimDisplay(a, b, true).mean; });
  time("ssimDisplayLuma", [&] { return ssimDisplayLuma(a, b).mean; });
  time("ssimLinearLuminance", [&] { return ssimLinearLuminance(fa, fb).mean; });
  time("psnrDisplay", [&] { return psnrDisplay(a, b); });
  time("relativeMse", [&] { return relativeMse(fa, fb); });
  time("relativeErrorImage", [&] { return double(relativeErrorImage(fa, fb, 1.0).pixels[0]); });
}
