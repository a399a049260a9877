#pragma once
// bench's command line: which scenes, methods and knobs to sweep, and where results go.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "apps/common/bake_flags.h"

namespace bounce::bench {

// The swept bake flags (patches, rays, bounces, compressions, drop budgets, first-bounce
// modes, sender samples, vertex gather rays, the patch samples and jobs) come from
// apps/common/bake_flags.h, with their ranges.
struct Options : cli::BakeFlagLists {
  std::vector<std::string> scenes = {"cornell-box"};  // cornell-box | sponza | glTF path
  std::vector<std::string> methods = {"multibounce", "iterative", "iterative-sparse", "temporal", "local"};
  std::vector<uint32_t> samples;  // temporal Q; empty: 8 16 32 64 128 (quick: 8 32)
  std::vector<float> blends = {0.9f};  // temporal w
  uint32_t frames = 9;            // timed frames per configuration (median)
  uint32_t width = 0, height = 0;  // 0: per scene (Cornell 512x512, others 1280x720)
  bool quick = false;
  std::string jsonPath;            // required
  std::string csvPath;             // default: jsonPath with .csv
  std::string reportDir;           // HTML report (and images) when set
  bool accuracy = true;            // --no-reference: timings only
  uint32_t referenceSpp = 0;       // 0: per scene (Cornell 1024, others 256; quick: 512, 64)
  std::filesystem::path referenceCache = "out/reference-cache";
  // The local matrix (method local): budgets N_L, patches changed per update, the walk.
  std::vector<uint32_t> localPatches = {4096};
  std::vector<uint32_t> opsBudgets = {64};
  uint32_t localFrames = 24;       // frames of the walk (quick: 8)
  uint32_t localGlobalPatches = 0; // the global matrix at the sampled frames, for comparison (0: none)
  std::filesystem::path cameraPath;  // the walk; default: the scene's own (sponza-walk, corridor-walk, ...)
  std::filesystem::path storeCache = "out/store-cache";
  bool help = false;               // --help, alone
};

std::string usage();
// Throws bounce::Error naming the flag and the problem.
Options parseOptions(const std::vector<std::string>& args);

bool wants(const Options& o, const std::string& method);
std::vector<uint32_t> patchTargets(const Options& o, const std::string& scene);
uint32_t referenceSpp(const Options& o, const std::string& scene);

}  // namespace bounce::bench
