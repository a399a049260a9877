#pragma once
// The sRGB transfer function exactly as IEC 61966-2-1:1999 defines it (linear segment
// 12.92 below 0.0031308, else 1.055 x^(1/2.4) - 0.055). A reference for tests and for CPU
// code that needs the textbook curve; the display path goes through OpenColorIO
// (display_transform.h), whose curve differs by < 1e-5 (see ocio_config.h).
#include <cmath>

namespace bounce::colour {

inline float srgbEncodeIec(float linear) {
  return linear <= 0.0031308f ? 12.92f * linear
                              : 1.055f * std::pow(linear, 1.0f / 2.4f) - 0.055f;
}

inline float srgbDecodeIec(float encoded) {
  return encoded <= 0.04045f ? encoded / 12.92f
                             : std::pow((encoded + 0.055f) / 1.055f, 2.4f);
}

}  // namespace bounce::colour
