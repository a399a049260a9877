#include "apps/bench/measure.h"

#include <algorithm>
#include <cmath>

#include "engine/bake/progress.h"
#include "engine/profile/timing_stats.h"

namespace bounce::bench {

std::atomic<bool> g_interrupted{false};

void stopIfInterrupted() {
  if (g_interrupted) throw bake::Cancelled();
}

Timing measure(passes::Renderer& r, const passes::FrameParams& base, VkExtent2D extent, uint32_t frames) {
  passes::FrameParams p = base;
  p.forceGi = true;
  std::vector<profile::FrameTiming> recorded;
  for (uint32_t f = 0; f < frames + 2; ++f) {
    r.renderOffscreen(p, extent, false);
    stopIfInterrupted();
    if (f < 2) continue;
    profile::FrameTiming t;
    t.frameIndex = f;
    double end = 0;
    for (const fg::PassTiming& pt : r.timings()) {
      t.passes.push_back({pt.name, pt.startMs, pt.durationMs});
      end = std::max(end, pt.startMs + pt.durationMs);
    }
    t.gpuMs = end;
    recorded.push_back(t);
  }
  Timing out;
  std::vector<double> gi;
  for (const profile::FrameTiming& t : recorded) {
    double sum = 0;
    for (const auto& pt : t.passes)
      if (pt.pass.rfind("gi ", 0) == 0) sum += pt.gpuMs;
    gi.push_back(sum);
  }
  out.giMs = profile::computeStats(gi).medianMs;
  out.frameMs = profile::computeFrameStats(recorded).medianMs;
  for (const profile::PassStats& s : profile::computePassStats(recorded)) out.passMs[s.pass] = s.stats.medianMs;
  return out;
}

nlohmann::json timingJson(const Timing& t) {
  nlohmann::json j;
  j["gi_ms"] = t.giMs;
  j["frame_ms"] = t.frameMs;
  j["pass_ms"] = t.passMs;
  return j;
}

double gatherPassMs(const nlohmann::json& record) {
  double ms = 0;
  for (const auto& [pass, v] : record["pass_ms"].items())
    if (pass.rfind("gi gather", 0) == 0 || pass.rfind("gi bounce", 0) == 0 || pass.rfind("gi temporal", 0) == 0 ||
        pass == "gi first bounce")
      ms += v.get<double>();
  return ms;
}

namespace {

double lum(const glm::vec3& v) { return 0.2126 * v.r + 0.7152 * v.g + 0.0722 * v.b; }

}  // namespace

double energyError(const std::vector<glm::vec3>& h, const std::vector<glm::vec3>& exact, const bake::PatchSet& p) {
  double num = 0, den = 0;
  for (size_t i = 0; i < h.size(); ++i) {
    num += p.patches[i].area * std::abs(lum(h[i] - exact[i]));
    den += p.patches[i].area * std::abs(lum(exact[i]));
  }
  return den > 0 ? num / den : 0.0;
}

std::pair<double, double> patchError(const std::vector<glm::vec3>& h, const std::vector<glm::vec3>& exact) {
  double mean = 0;
  for (const glm::vec3& e : exact) mean += std::abs(lum(e));
  mean /= std::max<size_t>(exact.size(), 1);
  double sum = 0, worst = 0;
  for (size_t i = 0; i < h.size(); ++i) {
    const double e = std::abs(lum(h[i] - exact[i])) / std::max(std::abs(lum(exact[i])), 0.01 * mean + 1e-30);
    sum += e, worst = std::max(worst, e);
  }
  return {sum / std::max<size_t>(h.size(), 1), worst};
}

}  // namespace bounce::bench
