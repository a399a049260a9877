#pragma once
// The deterministic random numbers of form-factor and vertex-gather rays (private to
// engine/bake; form_factors.h): a shuffled, Owen-scrambled 4D Sobol sequence per (seed, patch),
// the cosine-weighted hemisphere and the basis about a normal. Every number a ray uses is a
// function of (seed, patch, ray index) only, so F does not depend on the thread count or on the
// order in which patches are traced.
#include <cmath>
#include <cstdint>

#include <glm/glm.hpp>

namespace bounce::bake::rays {

inline uint32_t mix32(uint32_t x) {  // a 32-bit avalanche mix (xorshift-multiply rounds)
  x ^= x >> 16;
  x *= 0x21f0aaadu;
  x ^= x >> 15;
  x *= 0x735a2d97u;
  x ^= x >> 15;
  return x;
}

inline uint32_t reverseBits(uint32_t x) {
  x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
  x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
  x = ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
  return __builtin_bswap32(x);
}

// Hash-based Owen scrambling (Burley 2020, "Practical Hash-based Owen Scrambling"). This
// permutation of 32-bit words changes each bit only as a function of the bits below it (adding a
// seed, xor with multiples by even numbers); on bit-reversed values that is a nested uniform
// scramble of the binary digits of a point in [0,1): each digit is flipped depending on the
// digits above it. Applied to the sample index (also reversed) it shuffles aligned blocks of
// points, keeping the net property of every block of 2^k points.
inline uint32_t lowToHighPermute(uint32_t x, uint32_t seed) {
  x += seed;
  x ^= x * 0x6c50b47cu;
  x ^= x * 0xb82f1e52u;
  x ^= x * 0xc7afe638u;
  x ^= x * 0x8d22f6e6u;
  return x;
}

inline float unitFloat(uint32_t x) { return float(x >> 8) * 0x1p-24f; }  // [0, 1)

// The first four Sobol dimensions as direction numbers from their primitive polynomials and
// initial values (Joe & Kuo's table: dimension 2 is x + 1, 3 is x^2 + x + 1 with m = 1, 3, 4 is
// x^3 + x + 1 with m = 1, 3, 1), as byte tables: a Sobol coordinate is linear over GF(2) in the
// index bits.
struct Sobol4Tables {
  uint32_t byte[4][4][256] = {};  // [dimension][index byte][byte value]
  constexpr Sobol4Tables() {
    struct Poly {
      int degree;
      uint32_t a;  // inner coefficients a_1 .. a_{s-1}, a_1 the highest bit
      uint32_t m[3];
    };
    const Poly polys[3] = {{1, 0, {1}}, {2, 1, {1, 3}}, {3, 1, {1, 3, 1}}};
    uint32_t v[4][32] = {};
    for (int k = 0; k < 32; ++k) v[0][k] = 1u << (31 - k);  // van der Corput
    for (int d = 1; d < 4; ++d) {
      const Poly& p = polys[d - 1];
      uint32_t m[32] = {};
      for (int k = 0; k < 32; ++k) {
        if (k < p.degree) {
          m[k] = p.m[k];
          continue;
        }
        uint32_t x = m[k - p.degree] ^ (m[k - p.degree] << p.degree);
        for (int j = 1; j < p.degree; ++j)
          if ((p.a >> (p.degree - 1 - j)) & 1) x ^= m[k - j] << j;
        m[k] = x;
      }
      for (int k = 0; k < 32; ++k) v[d][k] = m[k] << (31 - k);
    }
    for (int d = 0; d < 4; ++d)
      for (int b = 0; b < 4; ++b)
        for (uint32_t x = 0; x < 256; ++x) {
          uint32_t r = 0;
          for (int bit = 0; bit < 8; ++bit)
            if ((x >> bit) & 1) r ^= v[d][8 * b + bit];
          byte[d][b][x] = r;
        }
  }
  constexpr uint32_t operator()(int d, uint32_t i) const {
    return byte[d][0][i & 255] ^ byte[d][1][(i >> 8) & 255] ^ byte[d][2][(i >> 16) & 255] ^
           byte[d][3][i >> 24];
  }
};
inline constexpr Sobol4Tables kSobol4;  // built by the compiler

// The per-patch seeds: one for the index shuffle, one scramble per dimension.
struct Seeds4D {
  uint32_t shuffle, dim[4];
  Seeds4D(uint32_t seed, uint32_t patch) {
    uint32_t p = mix32(mix32(seed * 0x9e3779b9u + 0x7f4a7c15u) ^ (patch * 0x85ebca6bu + 0xc2b2ae35u));
    shuffle = mix32(p ^ 0x5851f42du);
    for (uint32_t d = 0; d < 4; ++d) dim[d] = mix32(p ^ (0x14057b7eu + 0x9e3779b9u * d));
  }
};

// Ray `index` of a patch: a point of the shuffled, Owen-scrambled 4D Sobol sequence. Its first
// two coordinates (a (0,2)-sequence, the best stratified pair) choose the direction, the other
// two the position (a (2,2)-sequence); jointly the 4D points are stratified as well, which
// lowered the variance of F by 1.6-7 times against independent 2D strata for direction and
// position (measured on cube faces, 1024-4096 rays).
inline glm::vec4 rayCoordinates(uint32_t index, const Seeds4D& s) {
  uint32_t i = reverseBits(lowToHighPermute(reverseBits(index), s.shuffle));
  glm::vec4 u;
  for (int d = 0; d < 4; ++d)
    u[d] = unitFloat(reverseBits(lowToHighPermute(reverseBits(kSobol4(d, i)), s.dim[d])));
  return u;
}

// Cosine-weighted hemisphere direction (z up) through the concentric square-to-disk map, which
// keeps strata compact.
inline glm::vec3 cosineHemisphere(glm::vec2 u) {
  float a = 2 * u.x - 1, b = 2 * u.y - 1;
  float r, phi;
  if (a == 0 && b == 0) return {0, 0, 1};
  if (std::fabs(a) > std::fabs(b)) {
    r = a;
    phi = 0.785398163f * (b / a);
  } else {
    r = b;
    phi = 1.570796327f - 0.785398163f * (a / b);
  }
  float x = r * std::cos(phi), y = r * std::sin(phi);
  return {x, y, std::sqrt(std::max(0.0f, 1 - x * x - y * y))};
}

// An orthonormal basis around the unit vector n without a branch on a chosen axis (Duff et al.
// 2017).
inline void basis(const glm::vec3& n, glm::vec3& t, glm::vec3& b) {
  float sign = std::copysign(1.0f, n.z);
  float a = -1.0f / (sign + n.z);
  float c = n.x * n.y * a;
  t = {1 + sign * n.x * n.x * a, sign * c, -sign * n.x};
  b = {c, sign + n.y * n.y * a, -n.y};
}

}  // namespace bounce::bake::rays
