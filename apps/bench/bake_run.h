#pragma once
// The sweep's bakes of one scene: a patch set per target patch count (PatchRun), and per ray
// count one bake of it (BakeRun) whose matrices - one per K, each in every format - the
// multi-bounce, iterative and temporal records measure.
#include <array>
#include <map>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "apps/bench/records.h"
#include "apps/bench/scene_run.h"
#include "engine/bake/bake.h"

namespace bounce::bench {

struct PatchRun {
  uint32_t target = 0;      // the asked patch count
  scene::Scene render;      // the refined mesh the patches are made of
  bake::PatchOptions options;
  bake::PatchSet patches;
  double seconds = 0;       // refinement and patches
  std::vector<glm::vec3> albedo;
  FrameSet direct;          // the engine's direct-only frame of `render` (with accuracy)
  int largestK = 0;         // of --bounces (inf the largest)
  // The uncompressed light H = T x of the largest K per ray count (the scene's B0, a random
  // B0): after the ray counts, each is compared with the largest one's (form_factor_noise).
  std::map<uint32_t, std::array<std::vector<glm::dvec3>, 2>> lightByRays;

  uint32_t size() const { return uint32_t(patches.size()); }
};

struct BakeRun {
  SceneRun& s;
  PatchRun& p;
  uint32_t rays = 0;
  bake::Bake b;             // its patches and form factors; the matrix of the format measured now
  double formFactorSeconds = 0;
  nlohmann::json base;      // the fields every record of this bake has
  std::vector<glm::vec3> b0;      // the scene's primary radiosity, from the first GPU run
  std::vector<glm::vec3> random;  // the random B0 of the compression error and the form-factor noise
  // What the temporal method samples: the block16 matrix of the largest K, and its exact
  // gather at the scene's lights.
  bake::CompressedMatrix temporalMatrix;
  std::vector<glm::vec3> temporalExact;
  bake::SparseMatrix senderFormFactors;  // computed where a format first needs it
  double senderSeconds = 0;
  SummaryInputs summary;

  // The record's "params": patches, target_patches, rays_per_patch.
  nlohmann::json params() const;
};

// "bounces": K, or "inf".
nlohmann::json bouncesJson(int K);

// The multi-bounce records of the matrix T of K bounces (T[0]; stats: its transport time):
// every compression, drop budget, first-bounce mode and sender setting of the sweep, and
// on block16 at the largest K the vertex gather's records.
void sweepMultiBounce(BakeRun& run, int K, const bake::DenseRGB& T, const bake::TransportStats& stats);

}  // namespace bounce::bench
