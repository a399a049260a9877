#pragma once
// Vulkan result checking. Failures a user can cause (no device, missing feature) are thrown
// as bounce::Error with a message naming the call; see engine/error.h.
#include <vulkan/vulkan.h>

#include "engine/error.h"

namespace bounce::vk {

const char* resultName(VkResult r);

[[noreturn]] void throwVkError(VkResult r, const char* call, const char* file, int line);

}  // namespace bounce::vk

#define BOUNCE_VK(call)                                                        \
  do {                                                                         \
    VkResult bounce_vk_result_ = (call);                                       \
    if (bounce_vk_result_ < 0)                                                 \
      ::bounce::vk::throwVkError(bounce_vk_result_, #call, __FILE__, __LINE__); \
  } while (0)
