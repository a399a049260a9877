// Per-pixel metrics: MSE and PSNR of display images, relative MSE of linear images.
#include <cmath>
#include <limits>
#include <string>

#include "engine/error.h"
#include "engine/metrics/checks.h"
#include "engine/metrics/metrics.h"

namespace bounce::metrics {

double mseDisplay(const image::ImageRGBA8& test, const image::ImageRGBA8& reference) {
  detail::checkPair("MSE (display)", test, reference);
  // Integer sum of squared differences: exact (at most 3 * 255^2 per pixel, so 64 bits hold
  // any image up to kMaxImageDimension^2 pixels many times over).
  uint64_t sum = 0;
  const size_t n = test.pixelCount();
  const uint8_t* a = test.pixels.data();
  const uint8_t* b = reference.pixels.data();
  for (size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) {
      const int d = int(a[i * 4 + c]) - int(b[i * 4 + c]);
      sum += uint64_t(d * d);
    }
  }
  return double(sum) / (3.0 * double(n));
}

double psnrDisplay(const image::ImageRGBA8& test, const image::ImageRGBA8& reference) {
  const double mse = mseDisplay(test, reference);
  if (mse == 0.0) return std::numeric_limits<double>::infinity();
  return 10.0 * std::log10(255.0 * 255.0 / mse);
}

double relativeMse(const image::ImageRGBA32F& test, const image::ImageRGBA32F& reference, double epsilon) {
  const char* metric = "relative MSE";
  detail::checkPair(metric, test, reference);
  if (!(epsilon > 0.0) || !std::isfinite(epsilon))
    throw Error(std::string(metric) + ": epsilon must be a positive finite number, got " +
                detail::formatNumber(epsilon));
  const size_t n = test.pixelCount();
  const float* a = test.pixels.data();
  const float* b = reference.pixels.data();
  double sum = 0.0;
  for (size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) {
      const double ref = b[i * 4 + c];
      const double d = double(a[i * 4 + c]) - ref;
      sum += d * d / (ref * ref + epsilon);
    }
  }
  return sum / (3.0 * double(n));
}

}  // namespace bounce::metrics
