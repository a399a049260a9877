#pragma once
// Per-pass GPU timestamps: a pair per pass (before its barriers, after its commands) in one
// query pool. Read results only after the frame's fence has signalled.
#include <vulkan/vulkan.h>

#include <string>
#include <vector>

namespace bounce::fg {

struct PassTiming {
  std::string name;
  double startMs = 0;     // since the first pass's start
  double durationMs = 0;
};

class GpuTimer {
 public:
  GpuTimer(VkDevice device, VkPhysicalDevice physicalDevice, uint32_t queueFamily,
           uint32_t maxPasses = 64);
  ~GpuTimer();
  GpuTimer(const GpuTimer&) = delete;
  GpuTimer& operator=(const GpuTimer&) = delete;

  bool supported() const { return validBits_ != 0; }

  // Recording, called by Graph::execute.
  void reset(VkCommandBuffer cmd);
  void begin(VkCommandBuffer cmd, const std::string& pass);
  void end(VkCommandBuffer cmd);

  // Timings of the last recorded frame (waits for the queries to be available).
  std::vector<PassTiming> results() const;

 private:
  VkDevice device_;
  VkQueryPool pool_ = VK_NULL_HANDLE;
  uint32_t maxPasses_;
  uint32_t validBits_ = 0;
  double periodNs_ = 1;
  std::vector<std::string> names_;
};

}  // namespace bounce::fg
