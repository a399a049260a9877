#include "engine/vk/check.h"

#include <string>

namespace bounce::vk {

const char* resultName(VkResult r) {
  switch (r) {
#define BOUNCE_RESULT(x) \
  case x:                \
    return #x;
    BOUNCE_RESULT(VK_SUCCESS)
    BOUNCE_RESULT(VK_NOT_READY)
    BOUNCE_RESULT(VK_TIMEOUT)
    BOUNCE_RESULT(VK_INCOMPLETE)
    BOUNCE_RESULT(VK_SUBOPTIMAL_KHR)
    BOUNCE_RESULT(VK_ERROR_OUT_OF_HOST_MEMORY)
    BOUNCE_RESULT(VK_ERROR_OUT_OF_DEVICE_MEMORY)
    BOUNCE_RESULT(VK_ERROR_INITIALIZATION_FAILED)
    BOUNCE_RESULT(VK_ERROR_DEVICE_LOST)
    BOUNCE_RESULT(VK_ERROR_MEMORY_MAP_FAILED)
    BOUNCE_RESULT(VK_ERROR_LAYER_NOT_PRESENT)
    BOUNCE_RESULT(VK_ERROR_EXTENSION_NOT_PRESENT)
    BOUNCE_RESULT(VK_ERROR_FEATURE_NOT_PRESENT)
    BOUNCE_RESULT(VK_ERROR_INCOMPATIBLE_DRIVER)
    BOUNCE_RESULT(VK_ERROR_TOO_MANY_OBJECTS)
    BOUNCE_RESULT(VK_ERROR_FORMAT_NOT_SUPPORTED)
    BOUNCE_RESULT(VK_ERROR_SURFACE_LOST_KHR)
    BOUNCE_RESULT(VK_ERROR_NATIVE_WINDOW_IN_USE_KHR)
    BOUNCE_RESULT(VK_ERROR_OUT_OF_DATE_KHR)
#undef BOUNCE_RESULT
    default:
      return "VK_ERROR_(unknown)";
  }
}

void throwVkError(VkResult r, const char* call, const char* file, int line) {
  throw Error(std::string("Vulkan call failed with ") + resultName(r) + ": " + call + " (" + file +
              ":" + std::to_string(line) + ")");
}

}  // namespace bounce::vk
