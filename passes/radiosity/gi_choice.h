#pragma once
// Which radiosity GI chain runs (RadiosityPasses composes it), and how `--gi auto` chooses.
//   MultiBounce: gi inject -> gi gather (the baked multi-bounce matrix T, one product for all
//                bounces) [-> gi first bounce] -> gi spread | gi radiosity + gi vertex gather
//   Iterative:   gi inject -> gi bounce 1..K (the classic gather: K products with F, dense or
//                over its non-zeros) -> the same ends
//   Temporal:    gi inject -> gi temporal prep + gi temporal (alias-table samples of T's rows,
//                carried across frames) [-> gi first bounce] -> the same ends
// docs/radiosity.md describes the methods.
#include <cstdint>

#include "engine/bake/bake.h"
#include "engine/bake/temporal.h"

namespace bounce::passes {

enum class GiMethod { MultiBounce, Iterative, Temporal };

struct RadiosityOptions {
  GiMethod method = GiMethod::MultiBounce;
  int iterativeBounces = 3;         // GiMethod::Iterative: K products with F per frame (1..16)
  // GiMethod::Iterative over F's non-zeros alone (CSR, gi_bounce_sparse.comp) instead of the
  // dense F: the stronger classic baseline where F is sparse (R rays per patch: at most R
  // non-zeros per row).
  bool iterativeSparse = false;
  bake::TemporalOptions temporal;  // GiMethod::Temporal: samples Q, blend w, seed
  // Largest binding in bytes (0: the device's limits, vk::BindingLimits); every GI node cuts
  // larger matrices and tables into chunks of whole rows. Tests set it small to run the
  // chunked paths on small scenes.
  uint64_t maxBindingBytes = 0;
};

// What `--gi auto` (the walkthrough's default) runs for a bake: of the two ways to light its
// K bounces alike (up to the matrix's compression), the one that reads fewer bytes per frame.
// The multi-bounce gather reads the matrix once (and F's non-zeros once where it leaves them
// the first bounce); the classic gather over F's non-zeros reads
// F (8 bytes a non-zero) K times, and wins where F is sparse and K small (ray-cast form
// factors in an occluded scene: Sponza at K = 3). Infinite bounces: always the gather.
struct GiChoice {
  GiMethod method = GiMethod::MultiBounce;
  bool iterativeSparse = false;
  int iterativeBounces = 0;                  // the bake's K, where the classic gather is chosen
  uint64_t gatherBytes = 0, sparseBytes = 0;  // per frame: the matrix, K x F's non-zeros
};
GiChoice chooseGi(const bake::Bake& bake);

}  // namespace bounce::passes
