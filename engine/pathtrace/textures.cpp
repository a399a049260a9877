#include "engine/pathtrace/textures.h"

#include <algorithm>

#include "engine/colour/srgb.h"

namespace bounce::pathtrace {

SrgbTable::SrgbTable() {
  for (int i = 0; i < 256; ++i) v[i] = colour::srgbDecodeIec(float(i) / 255.0f);
}

const SrgbTable& srgbTable() {
  static const SrgbTable table;
  return table;
}

std::vector<scene::Texture> mipChain(const scene::Texture& t) {
  std::vector<scene::Texture> levels;
  uint32_t count = 0;
  for (uint32_t w = t.width, h = t.height; w > 1 || h > 1; w = std::max(1u, w / 2), h = std::max(1u, h / 2))
    ++count;
  levels.reserve(count);
  const float* lut = srgbTable().v;
  const scene::Texture* above = &t;
  while (above->width > 1 || above->height > 1) {
    scene::Texture next;
    next.width = std::max(1u, above->width / 2);
    next.height = std::max(1u, above->height / 2);
    next.rgba8.resize(size_t(next.width) * next.height * 4);
    for (uint32_t y = 0; y < next.height; ++y)
      for (uint32_t x = 0; x < next.width; ++x) {
        const uint32_t x0 = std::min(2 * x, above->width - 1), x1 = std::min(2 * x + 1, above->width - 1);
        const uint32_t y0 = std::min(2 * y, above->height - 1), y1 = std::min(2 * y + 1, above->height - 1);
        const uint8_t* p[4] = {&above->rgba8[(size_t(y0) * above->width + x0) * 4],
                               &above->rgba8[(size_t(y0) * above->width + x1) * 4],
                               &above->rgba8[(size_t(y1) * above->width + x0) * 4],
                               &above->rgba8[(size_t(y1) * above->width + x1) * 4]};
        uint8_t* out = &next.rgba8[(size_t(y) * next.width + x) * 4];
        for (int k = 0; k < 3; ++k) {
          const float linear = 0.25f * (lut[p[0][k]] + lut[p[1][k]] + lut[p[2][k]] + lut[p[3][k]]);
          out[k] = uint8_t(std::lround(255.0f * std::clamp(colour::srgbEncodeIec(linear), 0.0f, 1.0f)));
        }
        out[3] = uint8_t((int(p[0][3]) + p[1][3] + p[2][3] + p[3][3] + 2) / 4);
      }
    levels.push_back(std::move(next));
    above = &levels.back();  // levels reserved below: the pointer stays valid
  }
  return levels;
}

}  // namespace bounce::pathtrace
