#pragma once
// Command line of the bake app.
#include <filesystem>
#include <string>
#include <vector>

#include "engine/bake/bake.h"

namespace bounce::bakeapp {

struct Options {
  std::filesystem::path scene;  // empty or "cornell-box": the built-in Cornell Box
  // The shared bake flags (apps/common/bake_flags.h); with no options, the parameters the
  // walkthrough's defaults also give, so its bake file is reused.
  bake::BakeParams params;
  std::filesystem::path out;    // empty: bake/<scene file stem>.bounce-bake
  // Set: write the scene-wide patch store (engine/local/patch_store.h) to this file instead of a
  // bake file; only --patches, --patch-size, --rays, --samples, --seed and --jobs apply.
  std::filesystem::path store;
  bool force = false;
  bool help = false;
};

// Throws bounce::Error naming the argument on anything unknown, missing or absurd.
Options parseOptions(const std::vector<std::string>& args);
std::string usage();

}  // namespace bounce::bakeapp
