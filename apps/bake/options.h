#pragma once
// Command line of the bake app.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "engine/bake/bake.h"

namespace bounce::bakeapp {

struct Options {
  std::filesystem::path scene;  // empty or "cornell-box": the built-in Cornell Box
  std::optional<uint32_t> patches;
  std::optional<float> patchSize;
  uint32_t rays = bake::FormFactorOptions{}.raysPerPatch;
  uint32_t vertexGather = 0;  // rays per vertex; 0: none
  uint32_t samples = bake::PatchOptions{}.samplesPerPatch;
  int bounces = bake::kInfiniteBounces;
  bake::Compression compression = bake::Compression::Block16;
  float dropBudget = bake::BakeParams{}.dropBudget;
  bake::FirstBounce firstBounce = bake::FirstBounce::Auto;  // --first-bounce
  bool senderSamples = true;                                // --sender-samples
  uint32_t seed = bake::FormFactorOptions{}.seed;
  unsigned jobs = 0;            // 0: all cores
  std::filesystem::path out;    // empty: bake/<scene file stem>.bounce-bake
  bool force = false;
  bool help = false;

  // The parameters the walkthrough's defaults also give, so its bake file is reused.
  bake::BakeParams params() const;
};

// Throws bounce::Error naming the argument on anything unknown, missing or absurd.
Options parseOptions(const std::vector<std::string>& args);
const char* usage();

}  // namespace bounce::bakeapp
