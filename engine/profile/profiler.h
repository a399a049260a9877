#pragma once
// Collects per-frame, per-pass GPU times reported by the frame graph (one timestamp pair per
// pass, offsets relative to the frame's first timestamp) and writes them out: a Chrome trace
// for Perfetto, an aligned summary table for the console, per-pass statistics as JSON.
//
//   profiler.beginFrame(frameIndex, nowMs());
//   for each pass: profiler.addPass(name, startMs, durationMs);
//   profiler.endFrame(frameGpuMs);
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/profile/chrome_trace.h"
#include "engine/profile/frame_timing.h"
#include "engine/profile/timing_stats.h"

namespace bounce::profile {

class Profiler {
 public:
  void beginFrame(uint64_t frameIndex, double cpuStartMs);
  void addPass(std::string_view pass, double gpuStartMs, double gpuMs);
  void endFrame(double frameGpuMs);

  // Completed frames, in the order they ended.
  const std::vector<FrameTiming>& frames() const { return frames_; }
  void clear();

  std::vector<PassStats> passStats() const { return computePassStats(frames_); }
  std::string summaryTable() const { return formatSummaryTable(frames_); }
  // Both throw bounce::Error naming the path when it cannot be written.
  void writeChromeTrace(const std::filesystem::path& path) const;
  void writeStatsJson(const std::filesystem::path& path) const;

 private:
  std::vector<FrameTiming> frames_;
  std::optional<FrameTiming> open_;  // the frame between beginFrame and endFrame
};

}  // namespace bounce::profile
