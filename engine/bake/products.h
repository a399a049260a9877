#pragma once
// Matrix-vector products in double precision, the building block of the CPU references and
// of the compression's error measures: the dense transport matrix (transport.h) and sparse
// rows (sparse.h: the form factors, the sender-sample columns, the vertex gather).
#include <vector>

#include <glm/glm.hpp>

#include "engine/bake/sparse.h"
#include "engine/bake/transport.h"

namespace bounce::bake {

// y = M x in double precision, for a dense matrix.
std::vector<glm::dvec3> multiply(const DenseRGB& m, const std::vector<glm::vec3>& x);
// y = F x in double precision, for the (colourless) form factors and an RGB x. Throws
// bounce::Error if the sizes disagree.
std::vector<glm::dvec3> multiply(const SparseMatrix& F, const std::vector<glm::vec3>& x);

}  // namespace bounce::bake
