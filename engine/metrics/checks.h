#pragma once
// Input checks shared by the metrics (internal to engine/metrics). Each throws bounce::Error
// whose message starts with the metric's name, e.g. "SSIM (display): images differ in size:
// test 64x48, reference 64x50".
#include <cstdint>
#include <span>
#include <string>

#include "engine/image/image.h"

namespace bounce::metrics::detail {

// A number for a message: %g, so 1e-40 does not print as 0.000000.
std::string formatNumber(double value);

// Both non-empty, equal in size, each pixel array exactly width*height*4 values.
void checkPair(const char* metric, const image::ImageRGBA8& test, const image::ImageRGBA8& reference);
// The same, and R, G, B finite everywhere (the first bad pixel is named, test image first).
void checkPair(const char* metric, const image::ImageRGBA32F& test,
               const image::ImageRGBA32F& reference);
// Non-empty, a pixel array of width*height*4 values, finite R, G, B.
void checkImage(const char* metric, const char* which, const image::ImageRGBA32F& image);
// At least kSsimWindowSize in both directions.
void checkSsimSize(const char* metric, uint32_t width, uint32_t height);
// A plane of width*height finite values.
void checkPlane(const char* metric, const char* which, std::span<const float> plane, uint32_t width,
                uint32_t height);

}  // namespace bounce::metrics::detail
