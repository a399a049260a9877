#pragma once
// Vulkan instance, physical device choice, logical device and one universal queue.
// Works on Mesa lavapipe and on any Vulkan 1.2+ GPU with synchronization2 and dynamic
// rendering (core in 1.3, extensions in 1.2) and VK_KHR_push_descriptor (passes bind their
// per-frame resources with push descriptors, so no descriptor set outlives a frame). Prefers a discrete GPU unless
// ContextOptions::deviceIndex picks one. With validation on, every message of the
// Khronos validation layer (warning or error) is recorded; tests fail on any.
#include <vulkan/vulkan.h>

#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace bounce::vk {

// Validation messages, shared so that messages raised while the device and instance are
// destroyed can still be read after the Context is gone (tests check it last).
struct MessageLog {
  mutable std::mutex mutex;
  std::vector<std::string> messages;
  size_t count() const { std::lock_guard lock(mutex); return messages.size(); }
  std::vector<std::string> all() const { std::lock_guard lock(mutex); return messages; }
};

struct ContextOptions {
  bool validation = false;              // enable VK_LAYER_KHRONOS_validation + messenger
  int deviceIndex = -1;                 // -1: choose (discrete > integrated > virtual > cpu)
  std::vector<const char*> instanceExtensions;  // e.g. from glfwGetRequiredInstanceExtensions
  bool swapchain = false;               // require VK_KHR_swapchain on the device
  bool printValidation = true;          // also print messages to stderr as they arrive
  bool syncValidation = true;           // with validation: also VK_EXT_validation_features sync checks
  std::shared_ptr<MessageLog> log;      // where messages go; created when null
};

// What a device offers, reduced to what bounce requires; kept apart from Vulkan queries so the
// requirement check is testable without a GPU.
struct DeviceCapabilities {
  std::string name;
  uint32_t apiVersion = 0;
  bool synchronization2 = false;
  bool dynamicRendering = false;
  bool graphicsComputeQueue = false;
  bool swapchainExtension = false;
  bool pushDescriptor = false;
  bool timestampsOnQueue = false;
};

// Returns one line per missing requirement ("<device>: missing <feature> (<how to get it>)").
std::vector<std::string> missingRequirements(const DeviceCapabilities& caps, bool needSwapchain);

// Device entry points that differ between Vulkan 1.3 core and 1.2 + KHR extensions.
struct DeviceFunctions {
  PFN_vkCmdPipelineBarrier2 cmdPipelineBarrier2 = nullptr;
  PFN_vkCmdBeginRendering cmdBeginRendering = nullptr;
  PFN_vkCmdEndRendering cmdEndRendering = nullptr;
  PFN_vkCmdPushDescriptorSetKHR cmdPushDescriptorSet = nullptr;
  PFN_vkCmdBeginDebugUtilsLabelEXT cmdBeginDebugUtilsLabel = nullptr;  // null without debug utils
  PFN_vkCmdEndDebugUtilsLabelEXT cmdEndDebugUtilsLabel = nullptr;
  PFN_vkSetDebugUtilsObjectNameEXT setDebugUtilsObjectName = nullptr;
};

struct DeviceInfo {
  uint32_t index;
  std::string name;
  VkPhysicalDeviceType type;
  uint32_t apiVersion;
};

class Context {
 public:
  explicit Context(const ContextOptions& options = {});
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  // All physical devices an instance sees (for --list-devices / --device N).
  static std::vector<DeviceInfo> listDevices();

  VkInstance instance() const { return instance_; }
  VkPhysicalDevice physicalDevice() const { return physical_; }
  VkDevice device() const { return device_; }
  VkQueue queue() const { return queue_; }
  uint32_t queueFamily() const { return queueFamily_; }
  const VkPhysicalDeviceProperties& properties() const { return properties_; }
  // "llvmpipe (LLVM 15.0.6, 256 bits) / Mesa 22.3.6" style description.
  std::string deviceDescription() const;

  bool timestampsSupported() const { return timestampValidBits_ != 0; }
  double timestampPeriodNs() const { return properties_.limits.timestampPeriod; }
  bool debugUtils() const { return debugUtils_; }  // labels and object names available

  // Validation messages (warnings and errors) seen so far.
  size_t validationMessageCount() const;
  std::vector<std::string> validationMessages() const;
  void clearValidationMessages();
  std::shared_ptr<MessageLog> messageLog() const { return log_; }

  uint32_t findMemoryType(uint32_t typeBits, VkMemoryPropertyFlags flags) const;

  // Records commands into a one-time command buffer, submits and waits for completion.
  void submitAndWait(const std::function<void(VkCommandBuffer)>& record) const;

  // Debug-utils helpers (no-ops without the extension).
  void setName(VkObjectType type, uint64_t handle, const char* name) const;
  void beginLabel(VkCommandBuffer cmd, const char* name) const;
  void endLabel(VkCommandBuffer cmd) const;

  VkCommandPool commandPool() const { return pool_; }
  const DeviceFunctions& fn() const { return fn_; }

 private:
  static VkBool32 VKAPI_PTR messengerCallback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                              VkDebugUtilsMessageTypeFlagsEXT types,
                                              const VkDebugUtilsMessengerCallbackDataEXT* data,
                                              void* user);

  // The constructor's stages, in order.
  void createInstance(const ContextOptions& options);        // with the validation messenger
  void choosePhysicalDevice(const ContextOptions& options);  // and its properties, queue family
  void createDevice(const ContextOptions& options);          // and its queue
  void loadDeviceFunctions();
  void createCommandPool();

  VkInstance instance_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  uint32_t queueFamily_ = 0;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  VkPhysicalDeviceProperties properties_{};
  VkPhysicalDeviceMemoryProperties memory_{};
  uint32_t timestampValidBits_ = 0;
  bool debugUtils_ = false;
  bool printValidation_ = true;
  std::string driverInfo_;

  DeviceFunctions fn_;

  std::shared_ptr<MessageLog> log_;
};

}  // namespace bounce::vk
