#pragma once
// In-memory images exchanged between the renderer and image files (engine/image/image_io.h).
// Both are RGBA, row-major, top row first (the Vulkan framebuffer orientation).
#include <cassert>
#include <cstdint>
#include <vector>

namespace bounce::image {

// Largest width or height any reader accepts: bigger headers are treated as corrupt so a
// damaged file cannot make us allocate gigabytes. 16384^2 RGBA32F is already 4 GiB.
inline constexpr uint32_t kMaxImageDimension = 16384;

// Scene-linear (or display-encoded) floating-point pixels.
struct ImageRGBA32F {
  uint32_t width = 0, height = 0;
  std::vector<float> pixels;  // width * height * 4

  ImageRGBA32F() = default;
  ImageRGBA32F(uint32_t w, uint32_t h) : width(w), height(h), pixels(size_t(w) * h * 4, 0.0f) {}

  float* at(uint32_t x, uint32_t y) {
    assert(x < width && y < height);
    return pixels.data() + (size_t(y) * width + x) * 4;
  }
  const float* at(uint32_t x, uint32_t y) const {
    assert(x < width && y < height);
    return pixels.data() + (size_t(y) * width + x) * 4;
  }
  size_t pixelCount() const { return size_t(width) * height; }
};

// Display-encoded 8-bit pixels (PNG).
struct ImageRGBA8 {
  uint32_t width = 0, height = 0;
  std::vector<uint8_t> pixels;  // width * height * 4

  ImageRGBA8() = default;
  ImageRGBA8(uint32_t w, uint32_t h) : width(w), height(h), pixels(size_t(w) * h * 4, 0) {}

  uint8_t* at(uint32_t x, uint32_t y) {
    assert(x < width && y < height);
    return pixels.data() + (size_t(y) * width + x) * 4;
  }
  const uint8_t* at(uint32_t x, uint32_t y) const {
    assert(x < width && y < height);
    return pixels.data() + (size_t(y) * width + x) * 4;
  }
  size_t pixelCount() const { return size_t(width) * height; }
};

// Quantizes display-encoded values in [0, 1] to 8 bits (clamped, rounded to nearest).
// Apply the display transform (engine/colour/display_transform.h) first: this does no
// colour conversion.
ImageRGBA8 quantizeToRgba8(const ImageRGBA32F& encoded);

}  // namespace bounce::image
