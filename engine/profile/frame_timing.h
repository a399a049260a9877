#pragma once
// Plain data recorded by the Profiler: what one frame's GPU timestamps said.
// All times are milliseconds. Pass start offsets are relative to the frame's first GPU
// timestamp (what the frame graph reports); cpuStartMs places the frame on a common clock.
#include <cstdint>
#include <string>
#include <vector>

namespace bounce::profile {

struct PassTiming {
  std::string pass;
  double gpuStartMs = 0.0;  // offset from the frame's first timestamp
  double gpuMs = 0.0;       // duration between the pass's timestamp pair
};

struct FrameTiming {
  uint64_t frameIndex = 0;
  double cpuStartMs = 0.0;  // when the frame began on the CPU clock (any fixed origin)
  double gpuMs = 0.0;       // whole frame, first to last GPU timestamp
  std::vector<PassTiming> passes;  // in recording order
};

}  // namespace bounce::profile
