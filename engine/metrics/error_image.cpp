// The false-colour map, relative-error images and the colour-bar legend.
#include <cmath>
#include <string>

#include "engine/error.h"
#include "engine/metrics/checks.h"
#include "engine/metrics/metrics.h"

namespace bounce::metrics {
namespace {

// Nine evenly spaced samples of matplotlib's "inferno" (van der Walt and Smith, 2015),
// sRGB-encoded, rounded to 8 bits. Nine stops keep the table hand-checkable; linear
// interpolation between them stays within a few 8-bit steps of the full 256-entry map and
// keeps lightness monotonic (tested).
constexpr uint8_t kInferno[9][3] = {
    {0, 0, 4},      {27, 12, 65},   {74, 12, 107},  {120, 28, 109}, {165, 44, 96},
    {207, 68, 70},  {237, 105, 37}, {251, 155, 6},  {252, 255, 164},
};
constexpr int kStops = 9;

void checkMax(const char* metric, const char* name, double value) {
  if (!(value > 0.0) || !std::isfinite(value))
    throw Error(std::string(metric) + ": " + name + " must be a positive finite number, got " +
                detail::formatNumber(value));
}

}  // namespace

std::array<uint8_t, 3> colourMap(double t) {
  if (!(t > 0.0)) return kColourMapZero;  // also NaN
  if (t >= 1.0) return {kInferno[kStops - 1][0], kInferno[kStops - 1][1], kInferno[kStops - 1][2]};
  const double s = t * (kStops - 1);
  const int i = int(s);
  const double f = s - i;
  std::array<uint8_t, 3> out{};
  for (int c = 0; c < 3; ++c)
    out[c] = uint8_t(std::lround(kInferno[i][c] + f * (double(kInferno[i + 1][c]) - kInferno[i][c])));
  return out;
}

image::ImageRGBA8 falseColourImage(std::span<const float> values, uint32_t width, uint32_t height,
                                   double maxValue) {
  const char* metric = "false-colour image";
  if (width == 0 || height == 0 || width > image::kMaxImageDimension || height > image::kMaxImageDimension)
    throw Error(std::string(metric) + ": size " + std::to_string(width) + "x" + std::to_string(height) +
                " is empty or larger than " + std::to_string(image::kMaxImageDimension));
  if (values.size() != size_t(width) * height)
    throw Error(std::string(metric) + ": " + std::to_string(values.size()) + " values for a " +
                std::to_string(width) + "x" + std::to_string(height) + " image");
  checkMax(metric, "maxValue", maxValue);
  image::ImageRGBA8 out(width, height);
  for (size_t i = 0; i < values.size(); ++i) {
    const std::array<uint8_t, 3> c = colourMap(values[i] / maxValue);
    out.pixels[i * 4 + 0] = c[0];
    out.pixels[i * 4 + 1] = c[1];
    out.pixels[i * 4 + 2] = c[2];
    out.pixels[i * 4 + 3] = 255;
  }
  return out;
}

image::ImageRGBA8 relativeErrorImage(const image::ImageRGBA32F& test, const image::ImageRGBA32F& reference,
                                     double maxError, double epsilon) {
  const char* metric = "relative error image";
  detail::checkPair(metric, test, reference);
  checkMax(metric, "maxError", maxError);
  checkMax(metric, "epsilon", epsilon);
  const size_t n = test.pixelCount();
  std::vector<float> error(n);
  const float* a = test.pixels.data();
  const float* b = reference.pixels.data();
  for (size_t i = 0; i < n; ++i) {
    const double ya = linearLuminance(a[i * 4], a[i * 4 + 1], a[i * 4 + 2]);
    const double yb = linearLuminance(b[i * 4], b[i * 4 + 1], b[i * 4 + 2]);
    error[i] = float(std::abs(ya - yb) / (std::abs(yb) + epsilon));
  }
  return falseColourImage(error, test.width, test.height, maxError);
}

image::ImageRGBA8 colourBarLegend(uint32_t width, uint32_t height) {
  if (width == 0 || height == 0 || width > image::kMaxImageDimension || height > image::kMaxImageDimension)
    throw Error("colour bar legend: size " + std::to_string(width) + "x" + std::to_string(height) +
                " is empty or larger than " + std::to_string(image::kMaxImageDimension));
  image::ImageRGBA8 out(width, height);
  for (uint32_t x = 0; x < width; ++x) {
    const std::array<uint8_t, 3> c = colourMap(width == 1 ? 0.0 : double(x) / (width - 1));
    for (uint32_t y = 0; y < height; ++y) {
      uint8_t* p = out.at(x, y);
      p[0] = c[0];
      p[1] = c[1];
      p[2] = c[2];
      p[3] = 255;
    }
  }
  return out;
}

}  // namespace bounce::metrics
