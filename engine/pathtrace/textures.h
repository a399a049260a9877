#pragma once
// Texture lookups of the path tracer as the GPU's sampler does them (private to
// engine/pathtrace): sRGB texels decoded before filtering, bilinear with REPEAT addressing, and
// the mip chain engine/vk builds, for trilinear filtering at a camera ray's footprint.
#include <glm/glm.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "engine/scene/scene.h"

namespace bounce::pathtrace {

// sRGB-decoded values of the 256 byte values.
struct SrgbTable {
  float v[256];
  SrgbTable();
};
const SrgbTable& srgbTable();

// Bilinear footprint of uv on a REPEAT-addressed w x h texture (texel centres at (i + 0.5) / w),
// like Vulkan's LINEAR filter at level 0.
struct Footprint {
  size_t i00, i10, i01, i11;  // byte offsets of the 4 texels
  float ax, ay;
};
inline Footprint footprint(const scene::Texture& t, glm::vec2 uv) {
  if (!std::isfinite(uv.x)) uv.x = 0;
  if (!std::isfinite(uv.y)) uv.y = 0;
  const float fu = uv.x - std::floor(uv.x), fv = uv.y - std::floor(uv.y);  // [0, 1]
  const float x = fu * float(t.width) - 0.5f, y = fv * float(t.height) - 0.5f;
  const float fx = std::floor(x), fy = std::floor(y);
  // fu, fv in [0, 1] put floor(x) in [-1, w - 1]: wrapping needs no division.
  const int64_t w = t.width, h = t.height, ix = int64_t(fx), iy = int64_t(fy);
  const size_t x0 = size_t(ix < 0 ? w - 1 : ix), x1 = size_t(ix + 1 >= w ? 0 : ix + 1);
  const size_t y0 = size_t(iy < 0 ? h - 1 : iy), y1 = size_t(iy + 1 >= h ? 0 : iy + 1);
  return {(y0 * size_t(w) + x0) * 4, (y0 * size_t(w) + x1) * 4, (y1 * size_t(w) + x0) * 4,
          (y1 * size_t(w) + x1) * 4, x - fx, y - fy};
}

inline float bilerp(const Footprint& f, float a, float b, float c, float d) {
  return (a * (1 - f.ax) + b * f.ax) * (1 - f.ay) + (c * (1 - f.ax) + d * f.ax) * f.ay;
}

// Linear RGB (sRGB-decoded per texel, then filtered, as an _SRGB format does).
inline glm::vec3 textureColour(const scene::Texture& t, glm::vec2 uv) {
  const Footprint f = footprint(t, uv);
  const uint8_t* p = t.rgba8.data();
  const float* lut = srgbTable().v;
  glm::vec3 c;
  for (int k = 0; k < 3; ++k)
    c[k] = bilerp(f, lut[p[f.i00 + k]], lut[p[f.i10 + k]], lut[p[f.i01 + k]], lut[p[f.i11 + k]]);
  return c;
}

// The mip chain the GPU builds for a texture (engine/vk: each level a linear blit of the one
// above, w / 2 x h / 2 at least 1): 2x2 box filter of sRGB-decoded colour (alpha as is),
// re-encoded to 8 bits as the _SRGB format stores it. levels[0] is the texture itself.
std::vector<scene::Texture> mipChain(const scene::Texture& t);

inline float textureAlpha(const scene::Texture& t, glm::vec2 uv) {
  const Footprint f = footprint(t, uv);
  const uint8_t* p = t.rgba8.data();
  return bilerp(f, p[f.i00 + 3], p[f.i10 + 3], p[f.i01 + 3], p[f.i11 + 3]) * (1.0f / 255.0f);
}

}  // namespace bounce::pathtrace
