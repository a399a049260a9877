#pragma once
// The exact multi-bounce operator of a local set of patches (docs/radiosity.md, "The local
// matrix"). Per colour channel c it keeps the resolvent
//   R_c = (I - X_c)^-1,   X_c = diag(rho_c) F   over `capacity` slots,
// in double precision. A free slot has an identity row and column and no coupling, so R is
// always the resolvent of the whole slot space: B = R B0 is the radiosity of the set, and
// H = F R B0 its patches' incident irradiance, exactly as the global matrix would give for a
// scene made of the set alone.
//
//   add(k patches)     the bordered update: with A the occupied slots and P the entering ones,
//                      S = I - X_PP - X_PA R X_AP (k x k, the Schur complement; for k = 1 the
//                      exact 1 / (1 - d) of one patch), then
//                        R_AA += (R X_AP) S^-1 (X_PA R),   R_AP = (R X_AP) S^-1,
//                        R_PA = S^-1 (X_PA R),             R_PP = S^-1;
//                      O(C^2 k) per channel with BLAS (C = capacity).
//   remove(k patches)  the exact downdate R_AA -= R_AP R_PP^-1 R_PA, then P's rows and
//                      columns back to identity; O(C^2 k).
//   refresh()          a fresh factorization of the same set (LAPACK LU and inverse), O(C^3):
//                      what a background refresh runs when drift() passes a bound.
//
// F is given per entering patch as its row (toward occupied and entering slots) and its
// column (from occupied slots): both from the patches' own form-factor rows, never one from
// the other (the estimated F is not exactly reciprocal).
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

namespace bounce::local {

// F between a patch and the patch in `slot`.
struct Coupling {
  uint32_t slot = 0;
  float value = 0;
};

struct EnteringPatch {
  uint32_t slot = 0;     // a free slot
  glm::vec3 albedo{0};   // rho, each channel in [0, 1)
  // F_{p,j} for j in occupied or entering slots (its own slot: F_pp of a non-flat patch).
  std::vector<Coupling> row;
  // F_{i,p} for i in occupied slots; entering patches give theirs in their rows.
  std::vector<Coupling> column;
};

class LocalOperator {
 public:
  // Throws bounce::Error for a capacity of 0 or above 65536.
  explicit LocalOperator(uint32_t capacity);

  uint32_t capacity() const { return capacity_; }
  uint32_t size() const { return size_; }  // occupied slots
  bool occupied(uint32_t slot) const { return slot < capacity_ && occupied_[slot]; }

  // Throws bounce::Error (and changes nothing) for a slot out of range, taken or given twice,
  // a coupling to a free slot, a non-finite or negative value, an albedo outside [0, 1), or
  // a set whose I - X is singular.
  void add(const std::vector<EnteringPatch>& patches);
  // Throws bounce::Error (and changes nothing) for a slot that is free or given twice.
  void remove(const std::vector<uint32_t>& slots);
  // Replaces R by a fresh factorization of the current set.
  void refresh();
  // max over occupied rows i of |R_i - fresh R_i|_1 / |fresh R_i|_1 over the channels: the
  // relative error of B = R B0 per patch for any non-negative B0 is at most this.
  double drift() const;

  // B = R b (b per slot; a free slot passes its entry through).
  std::vector<glm::dvec3> radiosity(const std::vector<glm::dvec3>& b) const;
  // H = F R b: the incident irradiance of each occupied slot (0 for free slots).
  std::vector<glm::dvec3> irradiance(const std::vector<glm::dvec3>& b) const;

  // R_c, capacity x capacity, row-major.
  const std::vector<double>& resolvent(int channel) const { return r_[channel]; }
  const std::vector<Coupling>& row(uint32_t slot) const { return rows_[slot]; }  // F's row in slots
  glm::vec3 albedo(uint32_t slot) const { return albedo_[slot]; }

 private:
  void checkEntering(const std::vector<EnteringPatch>& patches) const;
  std::vector<double> freshResolvent(int channel) const;

  uint32_t capacity_ = 0, size_ = 0;
  std::vector<double> r_[3];
  std::vector<std::vector<Coupling>> rows_;  // F per slot, in slot columns
  std::vector<glm::vec3> albedo_;
  std::vector<uint8_t> occupied_;
};

}  // namespace bounce::local
