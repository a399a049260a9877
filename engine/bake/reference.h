#pragma once
// The CPU reference of the GI passes, in double precision, straight from the definitions
// (no precomputed matrix): H = F sum_{k<K} X^k B0 with X = diag(rho) F.
//   bounces >= 1:         K explicit bounces (K sparse products)
//   kInfiniteBounces:     iterate B = B0 + X B to convergence (relative change < tolerance)
// Tests compare the GPU gather (and the baked matrices) with it.
#include <vector>

#include <glm/glm.hpp>

#include "engine/bake/products.h"

namespace bounce::bake {

struct ReferenceStats {
  int iterations = 0;
  double lastChange = 0;  // relative change of the last iteration
};

// Throws bounce::Error if the iteration does not converge in maxIterations (spectral radius
// >= 1) or the sizes disagree.
std::vector<glm::dvec3> referenceIndirect(const SparseMatrix& F, const std::vector<glm::vec3>& albedo,
                                          const std::vector<glm::vec3>& B0, int bounces,
                                          double tolerance = 1e-13, int maxIterations = 1000000,
                                          ReferenceStats* stats = nullptr);

// The vertex gather's irradiance per render vertex, E_v = sum_j G_vj (B0_j + rho_j H_j), in
// double precision (form_factors.h, computeVertexGather). Throws bounce::Error if sizes disagree.
std::vector<glm::dvec3> referenceVertexGather(const SparseMatrix& G, const std::vector<glm::vec3>& albedo,
                                              const std::vector<glm::vec3>& B0, const std::vector<glm::vec3>& H);

}  // namespace bounce::bake
