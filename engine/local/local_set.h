#pragma once
// Which patches the local matrix holds: the `budget` most important patches of the scene for
// the current viewer, changed a few at a time and with hysteresis so that patches at the
// boundary do not thrash (docs/radiosity.md, "The local matrix").
//
// Importance of patch i for a viewer at p looking along v:
//   score_i = A_i / (|c_i - p|^2 + (2 s)^2)               the solid angle it subtends (s: the
//                                                         patch size, so nearby patches do not
//                                                         dominate without bound)
//           * (1 + viewWeight * max(0, v . (c_i - p) / |c_i - p|))   in front of the viewer
//           * (1 + lightWeight * L_i / mean L)            the light it carries (its radiosity's
//                                                         luminance, when known)
// A member's score is multiplied by (1 + hysteresis): an outsider enters only by beating the
// weakest member by that factor. Each update swaps at most maxSwaps patches (the best
// outsiders against the weakest members), so the cost of one update of the local operator is
// bounded; a new set starts empty and fills maxSwaps a step.
#include <cstdint>
#include <span>
#include <vector>

#include <glm/glm.hpp>

namespace bounce::local {

// What the ranking needs of every patch of the scene (the store keeps it resident).
struct PatchSite {
  glm::vec3 centre{0};
  float area = 0;
};

struct LocalSetOptions {
  uint32_t budget = 4096;    // N_L: the most patches in the set
  uint32_t maxSwaps = 64;    // patches entering (and as many leaving) per update
  float hysteresis = 0.25f;  // a member's advantage
  float viewWeight = 1.0f;
  float lightWeight = 1.0f;
  float patchSize = 0;       // s above; 0: the sites' mean sqrt(area)
};

struct Viewer {
  glm::vec3 position{0};
  glm::vec3 forward{0, 0, -1};
};

struct SetChange {
  std::vector<uint32_t> leaving, entering;  // patch indices, ascending
  bool empty() const { return leaving.empty() && entering.empty(); }
};

class LocalSet {
 public:
  // Throws bounce::Error for no sites, a budget of 0 or above the sites' count, maxSwaps of 0,
  // or a negative or non-finite weight.
  LocalSet(std::vector<PatchSite> sites, const LocalSetOptions& options);

  // Ranks every patch for `viewer` (light: each patch's radiosity luminance, or empty) and
  // swaps up to maxSwaps patches; returns what changed (already applied to members()).
  SetChange update(const Viewer& viewer, std::span<const float> light = {});
  // The ranking alone: the score of every patch (members without their hysteresis bonus).
  std::vector<float> scores(const Viewer& viewer, std::span<const float> light = {}) const;

  const std::vector<uint32_t>& members() const { return members_; }  // ascending
  bool contains(uint32_t patch) const { return member_[patch] != 0; }
  uint32_t size() const { return uint32_t(members_.size()); }
  uint32_t patchCount() const { return uint32_t(sites_.size()); }
  const LocalSetOptions& options() const { return options_; }

 private:
  std::vector<PatchSite> sites_;
  LocalSetOptions options_;
  std::vector<uint32_t> members_;
  std::vector<uint8_t> member_;
};

}  // namespace bounce::local
