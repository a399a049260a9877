#pragma once
// What the compression tests share (tests/gi/gi_compression*.cpp, gi_block_format.cpp): small
// dense matrices and inputs, a reference half decoder, and the transport matrix of a synthetic
// closed box with its light.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <glm/glm.hpp>

#include "engine/bake/sparse.h"
#include "engine/bake/transport.h"

namespace bounce::bake {

inline DenseRGB zeroMatrix(uint32_t n) {
  DenseRGB m;
  m.n = n;
  for (auto& c : m.channel) c.assign(size_t(n) * n, 0.0f);
  return m;
}

inline void set(DenseRGB& m, uint32_t i, uint32_t j, glm::vec3 v) {
  for (int c = 0; c < 3; ++c) m.channel[c][size_t(i) * m.n + j] = v[c];
}

// Entries of random magnitude (a factor of 10) with one colour and a 2 % colour noise.
inline DenseRGB randomDense(uint32_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> magnitude(0.1f, 1.0f), noise(-0.02f, 0.02f);
  DenseRGB m = zeroMatrix(n);
  const glm::vec3 colour(1.0f, 0.8f, 0.6f);
  for (size_t k = 0; k < size_t(n) * n; ++k) {
    const float v = magnitude(rng) * 1e-3f;
    for (int c = 0; c < 3; ++c) m.channel[c][k] = v * colour[c] * (1.0f + noise(rng));
  }
  return m;
}

inline std::vector<glm::vec3> randomVector(uint32_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<glm::vec3> v(n);
  for (auto& x : v) x = glm::vec3(u(rng), u(rng), u(rng));
  return v;
}

inline float halfToFloatReference(uint16_t h) {  // zero and normal halves only, which is all the tests use
  if ((h & 0x7fff) == 0) return 0.0f;
  const float magnitude = std::ldexp(1.0f + float(h & 0x3ff) / 1024.0f, int((h >> 10) & 0x1f) - 15);
  return (h & 0x8000) ? -magnitude : magnitude;
}

// The transport matrix of a closed box: g x g patches on each inward face of the unit cube,
// Morton order of the centres (like buildPatches), point-to-disk form factors (no singularity
// at the edges) normalised to rows of 1, and albedos with a texture-like variation:
// `saturated` gives Cornell-box walls (red left, green right), otherwise mild colours like
// Sponza's averaged textures.
struct Box {
  SparseMatrix F;
  std::vector<glm::vec3> albedo;
  std::vector<glm::dvec3> centre, normal;
};

inline Box closedBox(int g, bool saturated) {
  struct Patch {
    glm::dvec3 centre, normal;
    int face;
    double u, v;
    uint64_t morton;
  };
  auto spread = [](uint64_t x) {
    uint64_t r = 0;
    for (int b = 0; b < 10; ++b) r |= ((x >> b) & 1u) << (3 * b);
    return r;
  };
  std::vector<Patch> patches;
  for (int face = 0; face < 6; ++face) {
    const int axis = face / 2;
    const double side = face % 2;
    for (int a = 0; a < g; ++a)
      for (int b = 0; b < g; ++b) {
        Patch p{};
        p.u = (a + 0.5) / g;
        p.v = (b + 0.5) / g;
        p.centre[axis] = side;
        p.centre[(axis + 1) % 3] = p.u;
        p.centre[(axis + 2) % 3] = p.v;
        p.normal[axis] = side > 0 ? -1.0 : 1.0;
        p.face = face;
        const glm::u64vec3 q(p.centre * 1023.0);
        p.morton = spread(q.x) | spread(q.y) << 1 | spread(q.z) << 2;
        patches.push_back(p);
      }
  }
  std::stable_sort(patches.begin(), patches.end(),
                   [](const Patch& a, const Patch& b) { return a.morton < b.morton; });
  Box box;
  const size_t n = patches.size();
  const double area = 1.0 / (double(g) * g);
  for (const Patch& p : patches) {
    box.centre.push_back(p.centre);
    box.normal.push_back(p.normal);
    glm::vec3 base = saturated ? glm::vec3(0.725f, 0.71f, 0.68f) : glm::vec3(0.65f, 0.6f, 0.55f);
    if (p.face == 0) base = saturated ? glm::vec3(0.63f, 0.065f, 0.05f) : glm::vec3(0.6f, 0.5f, 0.4f);
    if (p.face == 1) base = saturated ? glm::vec3(0.14f, 0.45f, 0.09f) : glm::vec3(0.45f, 0.5f, 0.6f);
    box.albedo.push_back(base * float(0.8 + 0.2 * std::sin(17.0 * p.u) * std::cos(11.0 * p.v)));
  }
  box.F.rows = box.F.cols = uint32_t(n);
  box.F.rowStart.push_back(0);
  std::vector<double> row(n);
  for (size_t i = 0; i < n; ++i) {
    double sum = 0;
    for (size_t j = 0; j < n; ++j) {
      row[j] = 0;
      const glm::dvec3 d = patches[j].centre - patches[i].centre;
      const double r2 = glm::dot(d, d);
      const double ci = glm::dot(patches[i].normal, d), cj = -glm::dot(patches[j].normal, d);
      if (patches[i].face == patches[j].face || ci <= 0 || cj <= 0) continue;
      sum += row[j] = ci * cj / r2 * area / (M_PI * r2 + area);
    }
    for (size_t j = 0; j < n; ++j)
      if (row[j] > 0) {
        box.F.column.push_back(uint32_t(j));
        box.F.value.push_back(float(row[j] / sum));
      }
    box.F.rowStart.push_back(box.F.value.size());
  }
  return box;
}

// Primary radiosity from a point light under the ceiling: albedo * cos / r^2.
inline std::vector<glm::vec3> lightInput(const Box& box) {
  std::vector<glm::vec3> B0(box.centre.size());
  for (size_t i = 0; i < B0.size(); ++i) {
    const glm::dvec3 d = glm::dvec3(0.5, 0.95, 0.5) - box.centre[i];
    const double r2 = glm::dot(d, d);
    B0[i] = box.albedo[i] * float(std::max(glm::dot(box.normal[i], d), 0.0) / (r2 * std::sqrt(r2)));
  }
  return B0;
}

}  // namespace bounce::bake
