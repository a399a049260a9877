#pragma once
// bench's command line: which scenes, methods and knobs to sweep, and where results go.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "engine/bake/compression.h"
#include "engine/bake/patches.h"

namespace bounce::bench {

struct Options {
  std::vector<std::string> scenes = {"cornell-box"};  // cornell-box | sponza | glTF path
  std::vector<std::string> methods = {"multibounce", "iterative", "iterative-sparse", "temporal"};
  std::vector<uint32_t> patches;  // target patch counts; empty: per scene (patchTargets)
  std::vector<uint32_t> rays;     // rays per patch; empty: {256, 1024} ({1024} with --quick)
  std::vector<int> bounces;       // empty: 1 2 3 5 8 inf (quick: 1 3 8 inf); kInfiniteBounces = inf
  std::vector<bake::Compression> compressions = {bake::Compression::Block16, bake::Compression::None};
  // Drop budgets of the block formats (compression.h); the first one feeds the summaries.
  std::vector<float> dropBudgets = {float(bake::kDefaultDropBudget)};
  // Where the compressed matrices keep the first bounce (compression.h, FirstBounce).
  std::vector<bake::FirstBounce> firstBounces = {bake::FirstBounce::Auto};
  // Where the first bounce is outside the matrix: over sender samples (on) or patches (off).
  std::vector<bool> senderSamples = {true};
  // Light-injection samples per patch (PatchOptions::samplesPerPatch): also the sender samples.
  uint32_t patchSamples = bake::PatchOptions{}.samplesPerPatch;
  std::vector<uint32_t> samples;  // temporal Q; empty: 8 16 32 64 128 (quick: 8 32)
  std::vector<float> blends = {0.9f};  // temporal w
  std::vector<uint32_t> vertexGather = {0};  // rays per vertex; 0: the patch blend
  uint32_t frames = 9;            // timed frames per configuration (median)
  uint32_t width = 0, height = 0;  // 0: per scene (Cornell 512x512, others 1280x720)
  bool quick = false;
  unsigned jobs = 0;               // bake and reference threads; 0: all cores
  std::string jsonPath;            // required
  std::string csvPath;             // default: jsonPath with .csv
  std::string reportDir;           // HTML report (and images) when set
  bool accuracy = true;            // --no-reference: timings only
  uint32_t referenceSpp = 0;       // 0: per scene (Cornell 1024, others 256; quick: 512, 64)
  std::filesystem::path referenceCache = "out/reference-cache";
};

const char* usage();
// Throws bounce::Error naming the flag and the problem.
Options parseOptions(const std::vector<std::string>& args);

bool wants(const Options& o, const std::string& method);
std::vector<uint32_t> patchTargets(const Options& o, const std::string& scene);
uint32_t referenceSpp(const Options& o, const std::string& scene);

}  // namespace bounce::bench
