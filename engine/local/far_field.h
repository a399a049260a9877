#pragma once
// The far field of the local matrix (docs/radiosity.md, "The local matrix"): the light of
// patches outside the local set, which the set's operator does not cover. Patches are grouped
// into clusters of `clusterSize` consecutive patches - in the bake's patch order (facing, then
// Morton order of the centres) a cluster is one orientation in one small region - and each
// patch's form-factor row is summed per cluster:
//   F_jc = sum_{k in c} F_jk        (far rows: a few dozen clusters per patch)
// Each GI frame the clusters' area-weighted radiosity B_c = sum A_k B_k / sum A_k (B_k = B0_k
// plus the bounced light the patch had when last in the set) gives every patch outside the
// set the incident irradiance H_j = sum_c F_jc B_c: all the light its row sees, at the
// clusters' resolution, instead of nothing.
#include <cstdint>
#include <vector>

#include "engine/local/local_matrix.h"

namespace bounce::local {

struct FarField {
  uint32_t clusterSize = 0, clusters = 0;
  std::vector<uint32_t> rowStart;  // patches + 1
  std::vector<uint32_t> cluster;   // ascending within a row
  std::vector<float> value;        // F_jc
};

// Reads every patch's row once. Throws bounce::Error for a clusterSize of 0 or a row naming a
// patch beyond `patches`.
FarField buildFarField(uint32_t patches, const RowSource& rows, uint32_t clusterSize = 128);

// The CPU reference of one far-field bounce: H_j = sum_c F_jc B_c for every patch, with B_c the
// area-weighted mean of `radiosity` over cluster c.
std::vector<glm::dvec3> farIrradiance(const FarField& far, const std::vector<float>& area,
                                      const std::vector<glm::vec3>& radiosity);

// The CPU reference of the GPU's far field over `bounces` bounces: each bounce lights the
// patches outside the set (member[j] == 0) from the clusters' B0 + b and sets their b_j to
// rho_j H_j, so the next bounce carries it further; members keep their b. Returns the last
// bounce's H (every patch); `bounced` ends as the GPU's does.
std::vector<glm::dvec3> farBounces(const FarField& far, const std::vector<float>& area,
                                   const std::vector<glm::vec3>& albedo, const std::vector<glm::vec3>& b0,
                                   const std::vector<uint8_t>& member, std::vector<glm::vec3>& bounced,
                                   uint32_t bounces);

}  // namespace bounce::local
