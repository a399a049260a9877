#pragma once
// The transport operator: from primary radiosity B0 (per patch, RGB) to the incident indirect
// irradiance H the forward pass multiplies by the pixel's albedo. With X_c = diag(rho_c) F:
//   K bounces:  T_K = F (I + X + ... + X^(K-1))   (T_1 = F: light reflected once)
//   infinite:   T   = F (I - X)^-1
// so that H = T B0 and the total radiosity is B = B0 + rho * H. Dense, one matrix per colour
// channel, fp32. Finite K: one chain T_1 = F, T_{k+1} = F + (F D_c) T_k, multi-threaded CSR x
// dense products (sgemm when F has more than 25 % non-zeros). Infinite: LU of (I - X)^T with
// OpenBLAS/LAPACK (T (I - X) = F), rejected when its condition estimate exceeds 1e6.
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "engine/bake/progress.h"
#include "engine/bake/sparse.h"

namespace bounce::bake {

constexpr int kInfiniteBounces = -1;
constexpr int kMaxBounces = 16;

// n x n, row-major, one array per channel (r, g, b). Row i = receiver patch i.
struct DenseRGB {
  uint32_t n = 0;
  std::vector<float> channel[3];

  float at(int c, uint32_t i, uint32_t j) const { return channel[c][size_t(i) * n + j]; }
  uint64_t bytes() const { return uint64_t(n) * n * 3 * sizeof(float); }
};

struct TransportStats {
  double seconds = 0;
};

// One matrix per entry of `bounces` (each 1..kMaxBounces or kInfiniteBounces), all finite K
// from one chain of products. `albedo` has F.rows entries in [0,1]. Throws bounce::Error for
// bad arguments, or when the infinite-bounce system is singular (a closed set of patches with
// albedo 1), naming the problem; bake::Cancelled when cancelled.
std::vector<DenseRGB> transportMatrices(const SparseMatrix& F, const std::vector<glm::vec3>& albedo,
                                        const std::vector<int>& bounces, unsigned jobs = 0,
                                        const Progress& progress = {}, TransportStats* stats = nullptr);

// "inf" or the number, for names and files.
std::string bouncesName(int bounces);

// Throws bounce::Error, prefixed with `what`, unless F is a well-formed square CSR matrix
// (ascending columns, finite values >= 0) and albedo has one entry in [0,1]^3 per row.
void validateTransportInputs(const SparseMatrix& F, const std::vector<glm::vec3>& albedo,
                             const char* what);

}  // namespace bounce::bake
