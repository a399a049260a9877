#pragma once
// Random streams and direction sampling of the path tracer (private to engine/pathtrace).
#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace bounce::pathtrace {

constexpr float kPi = 3.14159265358979323846f;

// SplitMix64's finaliser: a bijective 64-bit mix, good enough to key independent streams.
inline uint64_t mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// One stream per (seed, pixel, sample): SplitMix64 from a hashed start, so a pixel's samples
// are the same whichever thread or tile renders them.
struct Rng {
  uint64_t state = 0;
  Rng() = default;
  Rng(uint64_t seed, uint64_t pixel, uint64_t sample)
      : state(mix64(mix64(mix64(seed + 0x243f6a8885a308d3ull) ^ pixel) + sample * 0x9e3779b97f4a7c15ull)) {}
  float next() {
    state += 0x9e3779b97f4a7c15ull;
    return float(mix64(state) >> 40) * 0x1p-24f;  // [0, 1)
  }
};

// Frisvad-style orthonormal basis without branches on the sign (Duff et al. 2017).
inline void basis(glm::vec3 n, glm::vec3& t, glm::vec3& b) {
  const float s = std::copysign(1.0f, n.z);
  const float a = -1.0f / (s + n.z);
  const float bb = n.x * n.y * a;
  t = glm::vec3(1.0f + s * n.x * n.x * a, s * bb, -s * n.x);
  b = glm::vec3(bb, s + n.y * n.y * a, -n.y);
}

// A cosine-weighted direction around the unit normal n (two numbers of rng).
inline glm::vec3 cosineDirection(glm::vec3 n, Rng& rng) {
  const float u1 = rng.next(), u2 = rng.next();
  const float r = std::sqrt(u1), phi = 2 * kPi * u2;
  glm::vec3 t, b;
  basis(n, t, b);
  return r * std::cos(phi) * t + r * std::sin(phi) * b + std::sqrt(std::max(0.0f, 1 - u1)) * n;
}

inline bool finite(glm::vec3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

}  // namespace bounce::pathtrace
