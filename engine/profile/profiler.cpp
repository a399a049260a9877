#include "engine/profile/profiler.h"

#include <cassert>
#include <cmath>

namespace bounce::profile {

void Profiler::beginFrame(uint64_t frameIndex, double cpuStartMs) {
  assert(!open_ && "beginFrame called twice without endFrame");
  assert(std::isfinite(cpuStartMs));
  open_ = FrameTiming{frameIndex, cpuStartMs, 0.0, {}};
}

void Profiler::addPass(std::string_view pass, double gpuStartMs, double gpuMs) {
  assert(open_ && "addPass outside beginFrame/endFrame");
  assert(std::isfinite(gpuStartMs) && std::isfinite(gpuMs) && gpuMs >= 0.0);
  open_->passes.push_back({std::string(pass), gpuStartMs, gpuMs});
}

void Profiler::endFrame(double frameGpuMs) {
  assert(open_ && "endFrame without beginFrame");
  assert(std::isfinite(frameGpuMs) && frameGpuMs >= 0.0);
  open_->gpuMs = frameGpuMs;
  frames_.push_back(std::move(*open_));
  open_.reset();
}

void Profiler::clear() {
  frames_.clear();
  open_.reset();
}

void Profiler::writeChromeTrace(const std::filesystem::path& path) const {
  profile::writeChromeTrace(frames_, path);
}

void Profiler::writeStatsJson(const std::filesystem::path& path) const {
  profile::writeStatsJson(frames_, path);
}

}  // namespace bounce::profile
