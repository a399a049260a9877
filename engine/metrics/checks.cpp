// Input checks of the metrics: sizes, pixel-array lengths and non-finite values.
#include "engine/metrics/checks.h"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

#include "engine/error.h"
#include "engine/metrics/metrics.h"

namespace bounce::metrics::detail {
namespace {

std::string size(uint32_t w, uint32_t h) { return std::to_string(w) + "x" + std::to_string(h); }

[[noreturn]] void fail(const char* metric, const std::string& problem) {
  throw Error(std::string(metric) + ": " + problem);
}

void checkOne(const char* metric, const char* which, uint32_t w, uint32_t h, size_t valueCount) {
  if (w == 0 || h == 0) fail(metric, std::string(which) + " image is empty (" + size(w, h) + ")");
  const size_t expected = size_t(w) * h * 4;
  if (valueCount != expected)
    fail(metric, std::string(which) + " image " + size(w, h) + " holds " + std::to_string(valueCount) +
                     " values, expected " + std::to_string(expected));
}

template <class Image>
void checkSizes(const char* metric, const Image& test, const Image& reference) {
  checkOne(metric, "test", test.width, test.height, test.pixels.size());
  checkOne(metric, "reference", reference.width, reference.height, reference.pixels.size());
  if (test.width != reference.width || test.height != reference.height)
    fail(metric, "images differ in size: test " + size(test.width, test.height) + ", reference " +
                     size(reference.width, reference.height));
}

void checkFinite(const char* metric, const char* which, const image::ImageRGBA32F& image) {
  const size_t n = image.pixelCount();
  const float* p = image.pixels.data();
  for (size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) {
      const float v = p[i * 4 + c];
      if (std::isfinite(v)) continue;
      std::ostringstream s;
      s << which << " image pixel (" << i % image.width << ", " << i / image.width
        << ") has a non-finite value (" << "RGB"[c] << " = " << v << ")";
      fail(metric, s.str());
    }
  }
}

}  // namespace

std::string formatNumber(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

void checkPair(const char* metric, const image::ImageRGBA8& test, const image::ImageRGBA8& reference) {
  checkSizes(metric, test, reference);
}

void checkPair(const char* metric, const image::ImageRGBA32F& test,
               const image::ImageRGBA32F& reference) {
  checkSizes(metric, test, reference);
  checkFinite(metric, "test", test);
  checkFinite(metric, "reference", reference);
}

void checkImage(const char* metric, const char* which, const image::ImageRGBA32F& image) {
  checkOne(metric, which, image.width, image.height, image.pixels.size());
  checkFinite(metric, which, image);
}

void checkSsimSize(const char* metric, uint32_t width, uint32_t height) {
  if (width < uint32_t(kSsimWindowSize) || height < uint32_t(kSsimWindowSize))
    fail(metric, "images are " + size(width, height) + ", smaller than the " +
                     size(kSsimWindowSize, kSsimWindowSize) + " SSIM window");
}

void checkPlane(const char* metric, const char* which, std::span<const float> plane, uint32_t width,
                uint32_t height) {
  if (width == 0 || height == 0)
    fail(metric, std::string(which) + " plane is empty (" + size(width, height) + ")");
  if (plane.size() != size_t(width) * height)
    fail(metric, std::string(which) + " plane holds " + std::to_string(plane.size()) + " values, expected " +
                     size(width, height) + " = " + std::to_string(size_t(width) * height));
  for (size_t i = 0; i < plane.size(); ++i) {
    if (std::isfinite(plane[i])) continue;
    std::ostringstream s;
    s << which << " plane pixel (" << i % width << ", " << i / width << ") is not finite (" << plane[i]
      << ")";
    fail(metric, s.str());
  }
}

}  // namespace bounce::metrics::detail
