#pragma once
// The local matrix of a large scene (docs/radiosity.md, "The local matrix"): the patches of a
// LocalSet in the slots of a LocalOperator, kept exact as patches enter and leave, plus the
// light that reaches the set from the patches outside it.
//
// Rows come from the scene-wide store (or, in tests, from a global F) by global patch index.
// A patch's column - F_ip for the patches i already in the set - is read from their own rows
// (a reverse index over the members' rows), never from p's row: the estimated F is not
// reciprocal, and the original research's "row and column from the same data" was exact
// only for equal areas.
//
// The boundary term. A patch j outside the set has the outside radiosity B_out_j = B0_j + b_j:
// its primary radiosity of this frame plus the bounced light b_j it had when it last left the
// set (0 before it was ever in), and sends g_i = sum_{j outside} F_ij B_out_j to every member
// i. The set's radiosity is then
//   B_L = R (B0_L + rho_L g)   and its incident irradiance   H_L = F_LL B_L + g,
// exact when B_out is the outside patches' true radiosity, and at least the light of their
// direct lighting (one bounce from outside) when it is their B0. The original zeroed them,
// losing every path through them.
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include <glm/glm.hpp>

#include "engine/local/local_operator.h"
#include "engine/local/local_set.h"

namespace bounce::local {

// One patch's form-factor row over all patches of the scene (columns ascending).
struct RowView {
  std::span<const uint32_t> columns;
  std::span<const float> values;
};
using RowSource = std::function<RowView(uint32_t patch)>;

class LocalMatrix {
 public:
  // albedo: per patch of the scene. Throws bounce::Error for a capacity the operator refuses
  // or above the patch count.
  LocalMatrix(std::vector<glm::vec3> albedo, uint32_t capacity, RowSource rows);

  // Removes `change.leaving` (one downdate) then adds `change.entering` (one bordered update),
  // each into the lowest free slot. A leaving patch keeps the bounced light it had at the last
  // irradiance(). Throws bounce::Error (and changes nothing) for a patch that is not in the
  // set, already in it, or beyond capacity.
  void apply(const SetChange& change);

  // The incident irradiance H of every member (indexed by global patch; 0 outside the set)
  // for the primary radiosity b0 of every patch, with the boundary term (boundary = false:
  // without it, as if the outside were black).
  std::vector<glm::dvec3> irradiance(std::span<const glm::vec3> b0, bool boundary = true);

  // The part of the member in `slot`'s form-factor row toward patches outside the set (what
  // the boundary term g sums over): (patch, F) pairs.
  std::vector<std::pair<uint32_t, float>> outsideRow(uint32_t slot) const;

  int slotOf(uint32_t patch) const { return slot_[patch]; }  // -1 outside the set
  int patchIn(uint32_t slot) const { return patchIn_[slot]; }  // -1 free
  uint32_t size() const { return op_.size(); }
  uint32_t patchCount() const { return uint32_t(albedo_.size()); }
  const LocalOperator& op() const { return op_; }
  LocalOperator& op() { return op_; }

 private:
  std::vector<glm::vec3> albedo_;
  RowSource rows_;
  LocalOperator op_;
  std::vector<int> slot_, patchIn_;
  // incoming_[j]: (slot i, F_ij) of the members whose rows reach patch j.
  std::vector<std::vector<Coupling>> incoming_;
  std::vector<glm::vec3> bounced_;              // b per patch (see above)
  std::vector<glm::dvec3> lastB_, lastB0_;      // per slot: B and B0 of the last irradiance()
};

}  // namespace bounce::local
