#pragma once
// What the sweep measures of one configuration: median GPU times per frame (the GI passes,
// the whole frame, each pass) and the error of per-patch irradiance against an exact one.
#include <atomic>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "engine/bake/patches.h"
#include "passes/renderer.h"

namespace bounce::bench {

// Set by Ctrl-C (main.cpp): the sweep stops at the next configuration with bake::Cancelled,
// and what it recorded so far stays in the JSON file.
extern std::atomic<bool> g_interrupted;
void stopIfInterrupted();

struct Timing {
  double giMs = 0, frameMs = 0;
  std::map<std::string, double> passMs;
};

// Median GPU times over `frames` frames that all run the GI passes (after 2 warm-up frames).
Timing measure(passes::Renderer& r, const passes::FrameParams& base, VkExtent2D extent, uint32_t frames);

// The record fields gi_ms, frame_ms and pass_ms.
nlohmann::json timingJson(const Timing& t);

// The gather passes of a record alone, ms per frame: gi gather (multi-bounce), gi bounce 1..K
// (iterative) or gi temporal prep + gi temporal, and gi first bounce where the matrix leaves it
// out; inject and spread are the same for every method.
double gatherPassMs(const nlohmann::json& record);

// Area-weighted sum |lum(H - H*)| / sum |lum H*| over patches: the error of the indirect light
// as the image sees it (bright, large patches count more).
double energyError(const std::vector<glm::vec3>& h, const std::vector<glm::vec3>& exact, const bake::PatchSet& p);

// Per-patch relative error |lum(H - H*)| / lum H*, mean and max over patches; receivers below
// 1 % of the mean are measured against 1 % of the mean (as bake::measureCompressionError).
std::pair<double, double> patchError(const std::vector<glm::vec3>& h, const std::vector<glm::vec3>& exact);

}  // namespace bounce::bench
