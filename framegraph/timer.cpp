#include "framegraph/timer.h"

#include <algorithm>

#include "framegraph/graph.h"

namespace bounce::fg {

GpuTimer::GpuTimer(VkDevice device, VkPhysicalDevice physicalDevice, uint32_t queueFamily,
                   uint32_t maxPasses)
    : device_(device), maxPasses_(maxPasses) {
  VkPhysicalDeviceProperties props;
  vkGetPhysicalDeviceProperties(physicalDevice, &props);
  periodNs_ = props.limits.timestampPeriod;
  uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(physicalDevice, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(physicalDevice, &count, families.data());
  if (queueFamily < count) validBits_ = families[queueFamily].timestampValidBits;
  if (!supported()) return;
  VkQueryPoolCreateInfo info{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
  info.queryType = VK_QUERY_TYPE_TIMESTAMP;
  info.queryCount = 2 * maxPasses_;
  if (vkCreateQueryPool(device_, &info, nullptr, &pool_) != VK_SUCCESS)
    throw GraphError("frame graph: vkCreateQueryPool failed");
}

GpuTimer::~GpuTimer() {
  if (pool_) vkDestroyQueryPool(device_, pool_, nullptr);
}

void GpuTimer::reset(VkCommandBuffer cmd) {
  names_.clear();
  if (pool_) vkCmdResetQueryPool(cmd, pool_, 0, 2 * maxPasses_);
}

void GpuTimer::begin(VkCommandBuffer cmd, const std::string& pass) {
  if (!pool_ || names_.size() >= maxPasses_) {
    names_.push_back(pass);  // counted but not timed
    return;
  }
  names_.push_back(pass);
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, pool_,
                       uint32_t(2 * (names_.size() - 1)));
}

void GpuTimer::end(VkCommandBuffer cmd) {
  if (!pool_ || names_.empty() || names_.size() > maxPasses_) return;
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, pool_,
                       uint32_t(2 * (names_.size() - 1) + 1));
}

std::vector<PassTiming> GpuTimer::results() const {
  std::vector<PassTiming> out;
  uint32_t timed = uint32_t(std::min<size_t>(names_.size(), maxPasses_));
  if (!pool_ || timed == 0) return out;
  std::vector<uint64_t> ticks(2 * timed);
  VkResult r = vkGetQueryPoolResults(device_, pool_, 0, 2 * timed, ticks.size() * sizeof(uint64_t),
                                     ticks.data(), sizeof(uint64_t),
                                     VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT);
  if (r != VK_SUCCESS) throw GraphError("frame graph: vkGetQueryPoolResults failed");
  uint64_t mask = validBits_ >= 64 ? ~0ull : (1ull << validBits_) - 1;
  uint64_t origin = ticks[0] & mask;
  for (uint32_t i = 0; i < timed; ++i) {
    uint64_t begin = ticks[2 * i] & mask, end = ticks[2 * i + 1] & mask;
    out.push_back({names_[i], double(begin - origin) * periodNs_ * 1e-6,
                   double(end - begin) * periodNs_ * 1e-6});
  }
  return out;
}

}  // namespace bounce::fg
