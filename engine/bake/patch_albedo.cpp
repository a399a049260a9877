// buildPatches()' albedo of each triangle (patch_build.h): the base colour times the texture
// averaged over the triangle, from stratified samples of a box-filtered mip pyramid.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "engine/bake/patch_build.h"

namespace bounce::bake::detail {
namespace {

// Texture averaging: about this many stratified samples per texel a triangle covers, within
// [kMinSide^2, kMaxSide^2] samples per triangle; a triangle covering more texels than that is
// sampled in a coarser level of a box-filtered mip pyramid.
constexpr double kSamplesPerTexel = 4.0;
constexpr int kMinSide = 2, kMaxSide = 8;

// sRGB-encoded 8-bit to linear (IEC 61966-2-1).
struct SrgbTable {
  float v[256];
  SrgbTable() {
    for (int i = 0; i < 256; ++i) {
      double c = i / 255.0;
      v[i] = float(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
    }
  }
};

// A base-colour texture in linear colour for averaging: level 0 is the sRGB RGBA8 texture,
// levels 1.. are box-filtered float (rgb, weight) with rgb premultiplied by the weight, the
// weight being alpha when texels count by coverage and 1 otherwise. Repeat wrapping (glTF's
// default sampler).
struct TexturePyramid {
  const scene::Texture* base = nullptr;
  bool alphaWeighted = false;
  struct Level {
    uint32_t width = 0, height = 0;
    std::vector<glm::vec4> texels;
  };
  std::vector<Level> levels;  // levels[0] is mip level 1

  int maxLevel() const {  // the 1 x 1 level
    int l = 0;
    for (uint32_t w = base->width, h = base->height; w > 1 || h > 1; w = (w + 1) / 2, h = (h + 1) / 2) ++l;
    return l;
  }
  glm::vec4 baseTexel(uint32_t x, uint32_t y, const SrgbTable& lut) const {
    const uint8_t* p = &base->rgba8[(size_t(y) * base->width + x) * 4];
    const float w = alphaWeighted ? p[3] / 255.0f : 1.0f;
    return glm::vec4(w * lut.v[p[0]], w * lut.v[p[1]], w * lut.v[p[2]], w);
  }
  void build(int upTo, const SrgbTable& lut) {
    uint32_t w = base->width, h = base->height;
    for (int l = 1; l <= upTo; ++l) {
      Level next;
      next.width = (w + 1) / 2, next.height = (h + 1) / 2;
      next.texels.resize(size_t(next.width) * next.height);
      const Level* prev = l == 1 ? nullptr : &levels.back();
      tbb::parallel_for(uint32_t(0), next.height, [&](uint32_t y) {
        for (uint32_t x = 0; x < next.width; ++x) {
          glm::vec4 sum(0);
          for (uint32_t dy = 0; dy < 2; ++dy)
            for (uint32_t dx = 0; dx < 2; ++dx) {
              uint32_t sx = (2 * x + dx) % w, sy = (2 * y + dy) % h;
              sum += prev ? prev->texels[size_t(sy) * w + sx] : baseTexel(sx, sy, lut);
            }
          next.texels[size_t(y) * next.width + x] = 0.25f * sum;
        }
      });
      levels.push_back(std::move(next));
      w = levels.back().width, h = levels.back().height;
    }
  }
  // Bilinear lookup in `level` (built by build()); returns (premultiplied rgb, weight).
  glm::vec4 sample(int level, glm::vec2 uv, const SrgbTable& lut) const {
    const uint32_t w = level ? levels[size_t(level - 1)].width : base->width;
    const uint32_t h = level ? levels[size_t(level - 1)].height : base->height;
    const double x = double(uv.x) * w - 0.5, y = double(uv.y) * h - 0.5;
    const double fx = std::floor(x), fy = std::floor(y);
    const float ax = float(x - fx), ay = float(y - fy);
    auto wrap = [](double i, uint32_t n) {
      return uint32_t(int64_t(i - double(n) * std::floor(i / double(n)))) % n;
    };
    const uint32_t x0 = wrap(fx, w), x1 = (x0 + 1) % w, y0 = wrap(fy, h), y1 = (y0 + 1) % h;
    auto texel = [&](uint32_t tx, uint32_t ty) {
      return level ? levels[size_t(level - 1)].texels[size_t(ty) * w + tx] : baseTexel(tx, ty, lut);
    };
    return (1 - ay) * ((1 - ax) * texel(x0, y0) + ax * texel(x1, y0)) +
           ay * ((1 - ax) * texel(x0, y1) + ax * texel(x1, y1));
  }
};

// The pyramid and level a textured triangle is sampled in, and the side of its sample grid.
struct TextureUse {
  int pyramid = -1, level = 0, side = 0;
};

// Pyramids per (texture, alpha-weighted) pair, to the coarsest level a triangle needs, and each
// triangle's use of them.
std::vector<TexturePyramid> texturePyramids(const PatchMesh& mesh, const SrgbTable& srgb,
                                             std::vector<TextureUse>& use) {
  const scene::Scene& scene = mesh.scene;
  const size_t nt = mesh.triangles();
  std::vector<TexturePyramid> pyramids(2 * scene.textures.size());
  for (size_t i = 0; i < pyramids.size(); ++i) {
    const scene::Texture& tex = scene.textures[i / 2];
    if (tex.width && tex.height && tex.rgba8.size() == size_t(tex.width) * tex.height * 4)
      pyramids[i].base = &tex, pyramids[i].alphaWeighted = i % 2 == 1;
  }
  use.assign(nt, TextureUse{});
  tbb::parallel_for(size_t(0), nt, [&](size_t t) {
    const scene::Material& m = triangleMaterial(mesh, t);
    if (m.baseColorTexture < 0 || size_t(m.baseColorTexture) >= scene.textures.size()) return;
    const int pi = 2 * m.baseColorTexture + (m.alphaMode != scene::AlphaMode::Opaque ? 1 : 0);
    const TexturePyramid& pyr = pyramids[size_t(pi)];
    if (!pyr.base) return;
    const glm::vec2 e1 = mesh.vertex(t, 1).uv - mesh.vertex(t, 0).uv, e2 = mesh.vertex(t, 2).uv - mesh.vertex(t, 0).uv;
    double samples = kSamplesPerTexel * 0.5 * std::abs(double(e1.x) * e2.y - double(e1.y) * e2.x) *
                     pyr.base->width * pyr.base->height;
    const int top = pyr.maxLevel();
    int level = 0;
    while (level < top && samples > double(kMaxSide * kMaxSide)) samples *= 0.25, ++level;
    use[t].pyramid = pi, use[t].level = level;
    use[t].side = int(std::clamp(std::ceil(std::sqrt(std::min(samples, 1e6))), double(kMinSide), double(kMaxSide)));
  });
  std::vector<int> needed(pyramids.size(), 0);
  for (const TextureUse& u : use)
    if (u.pyramid >= 0) needed[size_t(u.pyramid)] = std::max(needed[size_t(u.pyramid)], u.level);
  for (size_t i = 0; i < pyramids.size(); ++i)
    if (needed[i] > 0) pyramids[i].build(needed[i], srgb);
  return pyramids;
}

}  // namespace

const scene::Material& triangleMaterial(const PatchMesh& mesh, size_t t) {
  static const scene::Material defaultMaterial;
  const scene::Scene& scene = mesh.scene;
  if (mesh.tri[t].primitive != kNone) return scene.materials[scene.primitives[mesh.tri[t].primitive].material];
  return scene.materials.empty() ? defaultMaterial : scene.materials[0];
}

std::vector<glm::vec4> triangleAlbedo(const PatchMesh& mesh) {
  static const SrgbTable srgb;
  const size_t nt = mesh.triangles();
  std::vector<TextureUse> use;
  const std::vector<TexturePyramid> pyramids = texturePyramids(mesh, srgb, use);
  std::vector<glm::vec4> triAlbedo(nt);  // rgb, coverage
  tbb::parallel_for(size_t(0), nt, [&](size_t t) {
    const glm::vec3 factor = glm::vec3(triangleMaterial(mesh, t).baseColorFactor);
    if (use[t].pyramid < 0) {
      triAlbedo[t] = glm::vec4(factor, 1.0f);
      return;
    }
    const TexturePyramid& pyr = pyramids[size_t(use[t].pyramid)];
    const glm::vec2 uv0 = mesh.vertex(t, 0).uv, e1 = mesh.vertex(t, 1).uv - uv0, e2 = mesh.vertex(t, 2).uv - uv0;
    const int n = use[t].side;
    // n^2 sub-triangles of the barycentric grid, one jittered point in each.
    glm::dvec4 sum(0);
    uint64_t h = mix64(t);
    for (int i = 0; i < n; ++i)
      for (int j = 0; i + j < n; ++j)
        for (int down = 0; down < 2; ++down) {
          if (down && i + j > n - 2) continue;
          glm::vec2 c0 = down ? glm::vec2(i + 1, j) : glm::vec2(i, j);
          glm::vec2 c1 = down ? glm::vec2(i, j + 1) : glm::vec2(i + 1, j);
          glm::vec2 c2 = down ? glm::vec2(i + 1, j + 1) : glm::vec2(i, j + 1);
          h = mix64(h);
          float r1 = unitFloat(h), r2 = unitFloat(mix64(h ^ 0x5bd1e995u));
          if (r1 + r2 > 1) r1 = 1 - r1, r2 = 1 - r2;
          glm::vec2 ab = (c0 + r1 * (c1 - c0) + r2 * (c2 - c0)) / float(n);
          sum += glm::dvec4(pyr.sample(use[t].level, uv0 + ab.x * e1 + ab.y * e2, srgb));
        }
    glm::vec3 mean = sum.w > 0 ? glm::vec3(glm::dvec3(sum) / sum.w) : glm::vec3(0);
    triAlbedo[t] = glm::vec4(factor * mean, float(sum.w / double(n * n)));
  });
  return triAlbedo;
}

}  // namespace bounce::bake::detail
