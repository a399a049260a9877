#pragma once
// Per-pass statistics over recorded frames, and their text and JSON renderings.
#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "engine/profile/frame_timing.h"

namespace bounce::profile {

struct TimingStats {
  size_t count = 0;
  double meanMs = 0.0;
  double medianMs = 0.0;  // mean of the two middle samples when count is even
  double minMs = 0.0;
  double maxMs = 0.0;
};

// Summary of a list of samples; all zero for an empty list.
TimingStats computeStats(std::vector<double> samples);

struct PassStats {
  std::string pass;
  TimingStats stats;  // stats.count = frames in which the pass ran
};

// One entry per pass name, in first-seen order; passes that never ran are absent. A pass
// recorded twice in one frame contributes the sum of both, so each sample is "time spent in
// that pass during one frame".
std::vector<PassStats> computePassStats(std::span<const FrameTiming> frames);

// Whole-frame GPU time (FrameTiming::gpuMs) over all frames.
TimingStats computeFrameStats(std::span<const FrameTiming> frames);

// Aligned table: pass | frames | mean ms | median ms | min ms | max ms, one row per pass
// and a final "frame (GPU)" row for the whole frame.
std::string formatSummaryTable(std::span<const FrameTiming> frames);

// {"frames": N, "frame_gpu_ms": {...}, "passes": [{"name": ..., "frames": ..., "mean_ms": ...,
// "median_ms": ..., "min_ms": ..., "max_ms": ...}, ...]}. Throws bounce::Error naming the
// path when it cannot be written.
std::string statsJson(std::span<const FrameTiming> frames);
void writeStatsJson(std::span<const FrameTiming> frames, const std::filesystem::path& path);

}  // namespace bounce::profile
