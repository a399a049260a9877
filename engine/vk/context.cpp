#include "engine/vk/context.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>

#include "engine/vk/check.h"

namespace bounce::vk {
namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

bool hasLayer(const char* name) {
  uint32_t count = 0;
  vkEnumerateInstanceLayerProperties(&count, nullptr);
  std::vector<VkLayerProperties> layers(count);
  vkEnumerateInstanceLayerProperties(&count, layers.data());
  return std::any_of(layers.begin(), layers.end(),
                     [&](const VkLayerProperties& l) { return std::strcmp(l.layerName, name) == 0; });
}

bool hasInstanceExtension(const char* name) {
  uint32_t count = 0;
  vkEnumerateInstanceExtensionProperties(nullptr, &count, nullptr);
  std::vector<VkExtensionProperties> exts(count);
  vkEnumerateInstanceExtensionProperties(nullptr, &count, exts.data());
  return std::any_of(exts.begin(), exts.end(), [&](const VkExtensionProperties& e) {
    return std::strcmp(e.extensionName, name) == 0;
  });
}

std::vector<VkExtensionProperties> deviceExtensions(VkPhysicalDevice pd) {
  uint32_t count = 0;
  vkEnumerateDeviceExtensionProperties(pd, nullptr, &count, nullptr);
  std::vector<VkExtensionProperties> exts(count);
  vkEnumerateDeviceExtensionProperties(pd, nullptr, &count, exts.data());
  return exts;
}

bool hasExtension(const std::vector<VkExtensionProperties>& exts, const char* name) {
  return std::any_of(exts.begin(), exts.end(), [&](const VkExtensionProperties& e) {
    return std::strcmp(e.extensionName, name) == 0;
  });
}

int typeRank(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 4;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 3;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 1;
    default: return 0;
  }
}

const char* typeName(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete GPU";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated GPU";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual GPU";
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return "CPU";
    default: return "other";
  }
}

// Picks a queue family with graphics + compute (bounce uses one universal queue).
int universalFamily(VkPhysicalDevice pd, uint32_t* timestampBits) {
  uint32_t count = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &count, nullptr);
  std::vector<VkQueueFamilyProperties> families(count);
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &count, families.data());
  for (uint32_t i = 0; i < count; ++i) {
    const VkQueueFlags need = VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT;
    if ((families[i].queueFlags & need) == need) {
      if (timestampBits) *timestampBits = families[i].timestampValidBits;
      return int(i);
    }
  }
  return -1;
}

DeviceCapabilities queryCapabilities(VkPhysicalDevice pd) {
  DeviceCapabilities caps;
  VkPhysicalDeviceProperties props;
  vkGetPhysicalDeviceProperties(pd, &props);
  caps.name = props.deviceName;
  caps.apiVersion = props.apiVersion;
  const auto exts = deviceExtensions(pd);
  VkPhysicalDeviceSynchronization2Features sync2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SYNCHRONIZATION_2_FEATURES};
  VkPhysicalDeviceDynamicRenderingFeatures dyn{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DYNAMIC_RENDERING_FEATURES};
  sync2.pNext = &dyn;
  VkPhysicalDeviceFeatures2 f2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2, &sync2};
  const bool is13 = props.apiVersion >= VK_API_VERSION_1_3;
  if (props.apiVersion >= VK_API_VERSION_1_1) vkGetPhysicalDeviceFeatures2(pd, &f2);
  caps.synchronization2 =
      sync2.synchronization2 && (is13 || hasExtension(exts, VK_KHR_SYNCHRONIZATION_2_EXTENSION_NAME));
  caps.dynamicRendering =
      dyn.dynamicRendering && (is13 || hasExtension(exts, VK_KHR_DYNAMIC_RENDERING_EXTENSION_NAME));
  uint32_t tsBits = 0;
  caps.graphicsComputeQueue = universalFamily(pd, &tsBits) >= 0;
  caps.timestampsOnQueue = tsBits != 0;
  caps.swapchainExtension = hasExtension(exts, VK_KHR_SWAPCHAIN_EXTENSION_NAME);
  caps.pushDescriptor = hasExtension(exts, VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME);
  return caps;
}

}  // namespace

std::vector<std::string> missingRequirements(const DeviceCapabilities& caps, bool needSwapchain) {
  std::vector<std::string> missing;
  auto miss = [&](const std::string& what) { missing.push_back(caps.name + ": missing " + what); };
  if (caps.apiVersion < VK_API_VERSION_1_2)
    miss("Vulkan 1.2 (device reports " + std::to_string(VK_API_VERSION_MAJOR(caps.apiVersion)) + "." +
         std::to_string(VK_API_VERSION_MINOR(caps.apiVersion)) + ")");
  if (!caps.synchronization2)
    miss("feature synchronization2 (Vulkan 1.3 core or VK_KHR_synchronization2)");
  if (!caps.dynamicRendering)
    miss("feature dynamicRendering (Vulkan 1.3 core or VK_KHR_dynamic_rendering)");
  if (!caps.graphicsComputeQueue) miss("a queue family with both graphics and compute");
  if (!caps.pushDescriptor) miss("extension VK_KHR_push_descriptor");
  if (needSwapchain && !caps.swapchainExtension) miss("extension VK_KHR_swapchain");
  return missing;
}

std::vector<DeviceInfo> Context::listDevices() {
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.apiVersion = VK_API_VERSION_1_3;
  VkInstanceCreateInfo ci{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  ci.pApplicationInfo = &app;
  VkInstance instance;
  BOUNCE_VK(vkCreateInstance(&ci, nullptr, &instance));
  uint32_t count = 0;
  vkEnumeratePhysicalDevices(instance, &count, nullptr);
  std::vector<VkPhysicalDevice> pds(count);
  vkEnumeratePhysicalDevices(instance, &count, pds.data());
  std::vector<DeviceInfo> out;
  for (uint32_t i = 0; i < count; ++i) {
    VkPhysicalDeviceProperties p;
    vkGetPhysicalDeviceProperties(pds[i], &p);
    out.push_back({i, p.deviceName, p.deviceType, p.apiVersion});
  }
  vkDestroyInstance(instance, nullptr);
  return out;
}

VkBool32 VKAPI_PTR Context::messengerCallback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                              VkDebugUtilsMessageTypeFlagsEXT types,
                                              const VkDebugUtilsMessengerCallbackDataEXT* data,
                                              void* user) {
  auto* self = static_cast<Context*>(user);
  const char* level = (severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT) ? "error" : "warning";
  std::string msg = std::string("[vulkan ") + level + "] " + (data->pMessage ? data->pMessage : "");
  if (self->printValidation_) std::fprintf(stderr, "%s\n", msg.c_str());
  std::lock_guard lock(self->log_->mutex);
  self->log_->messages.push_back(std::move(msg));
  return VK_FALSE;
}

namespace {

// Chained into vkCreateInstance too, so that messages from vkCreateInstance/vkDestroyInstance
// are caught.
VkDebugUtilsMessengerCreateInfoEXT messengerCreateInfo(PFN_vkDebugUtilsMessengerCallbackEXT callback, void* user) {
  VkDebugUtilsMessengerCreateInfoEXT info{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
  info.messageSeverity =
      VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  info.messageType =
      VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
  info.pfnUserCallback = callback;
  info.pUserData = user;
  return info;
}

// The device --device N names, if it meets bounce's requirements.
VkPhysicalDevice requestedDevice(const std::vector<VkPhysicalDevice>& pds, int index, bool swapchain) {
  if (index >= int(pds.size())) {
    std::string list;
    for (uint32_t i = 0; i < pds.size(); ++i) {
      VkPhysicalDeviceProperties p;
      vkGetPhysicalDeviceProperties(pds[i], &p);
      list += "\n  " + std::to_string(i) + ": " + p.deviceName;
    }
    throw Error("--device " + std::to_string(index) + " is out of range; devices:" + list);
  }
  const auto missing = missingRequirements(queryCapabilities(pds[index]), swapchain);
  if (!missing.empty()) {
    std::string all;
    for (const auto& m : missing) all += "\n  " + m;
    throw Error("Vulkan device " + std::to_string(index) + " cannot run bounce:" + all);
  }
  return pds[index];
}

// The best-ranked device type among those that meet the requirements (the first of a rank).
VkPhysicalDevice bestDevice(const std::vector<VkPhysicalDevice>& pds, bool swapchain) {
  VkPhysicalDevice best = VK_NULL_HANDLE;
  std::string rejected;
  int bestRank = -1;
  for (VkPhysicalDevice pd : pds) {
    const auto missing = missingRequirements(queryCapabilities(pd), swapchain);
    if (!missing.empty()) {
      for (const auto& m : missing) rejected += "\n  " + m;
      continue;
    }
    VkPhysicalDeviceProperties p;
    vkGetPhysicalDeviceProperties(pd, &p);
    if (typeRank(p.deviceType) > bestRank) {
      bestRank = typeRank(p.deviceType);
      best = pd;
    }
  }
  if (!best) throw Error("no Vulkan device can run bounce:" + rejected);
  return best;
}

}  // namespace

Context::Context(const ContextOptions& options)
    : printValidation_(options.printValidation),
      log_(options.log ? options.log : std::make_shared<MessageLog>()) {
  createInstance(options);
  choosePhysicalDevice(options);
  createDevice(options);
  loadDeviceFunctions();
  createCommandPool();
}

// The instance with the validation layer and the debug-utils messenger when asked for.
void Context::createInstance(const ContextOptions& options) {
  std::vector<const char*> layers;
  std::vector<const char*> extensions = options.instanceExtensions;
  if (options.validation) {
    if (!hasLayer(kValidationLayer))
      throw Error(std::string("validation requested but ") + kValidationLayer +
                  " is not installed (Debian: apt-get install vulkan-validationlayers)");
    layers.push_back(kValidationLayer);
  }
  debugUtils_ = hasInstanceExtension(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  if (debugUtils_) extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  for (const char* e : options.instanceExtensions)
    if (!hasInstanceExtension(e)) throw Error(std::string("Vulkan instance lacks required extension ") + e);

  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "bounce";
  app.pEngineName = "bounce";
  app.apiVersion = VK_API_VERSION_1_3;

  VkDebugUtilsMessengerCreateInfoEXT messengerInfo = messengerCreateInfo(&Context::messengerCallback, this);
  const VkValidationFeatureEnableEXT syncFeature = VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT;
  VkValidationFeaturesEXT validationFeatures{VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT};
  validationFeatures.enabledValidationFeatureCount = 1;
  validationFeatures.pEnabledValidationFeatures = &syncFeature;

  VkInstanceCreateInfo ici{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  ici.pApplicationInfo = &app;
  ici.enabledLayerCount = uint32_t(layers.size());
  ici.ppEnabledLayerNames = layers.data();
  ici.enabledExtensionCount = uint32_t(extensions.size());
  ici.ppEnabledExtensionNames = extensions.data();
  if (options.validation && debugUtils_) {
    ici.pNext = &messengerInfo;
    if (options.syncValidation) messengerInfo.pNext = &validationFeatures;
  }
  VkResult r = vkCreateInstance(&ici, nullptr, &instance_);
  if (r == VK_ERROR_INCOMPATIBLE_DRIVER)
    throw Error("no Vulkan driver found (Debian: apt-get install mesa-vulkan-drivers for lavapipe)");
  BOUNCE_VK(r);
  messengerInfo.pNext = nullptr;

  if (options.validation && debugUtils_) {
    auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkCreateDebugUtilsMessengerEXT"));
    BOUNCE_VK(create(instance_, &messengerInfo, nullptr, &messenger_));
  }
}

// The requested device or the best one, and what bounce reads of it once.
void Context::choosePhysicalDevice(const ContextOptions& options) {
  uint32_t count = 0;
  vkEnumeratePhysicalDevices(instance_, &count, nullptr);
  std::vector<VkPhysicalDevice> pds(count);
  vkEnumeratePhysicalDevices(instance_, &count, pds.data());
  if (pds.empty()) throw Error("no Vulkan physical device found (Debian: apt-get install mesa-vulkan-drivers)");
  physical_ = options.deviceIndex >= 0 ? requestedDevice(pds, options.deviceIndex, options.swapchain)
                                       : bestDevice(pds, options.swapchain);

  vkGetPhysicalDeviceProperties(physical_, &properties_);
  vkGetPhysicalDeviceMemoryProperties(physical_, &memory_);
  queueFamily_ = uint32_t(universalFamily(physical_, &timestampValidBits_));
  if (!properties_.limits.timestampComputeAndGraphics) timestampValidBits_ = 0;

  VkPhysicalDeviceDriverProperties driver{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES};
  VkPhysicalDeviceProperties2 props2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2, &driver};
  vkGetPhysicalDeviceProperties2(physical_, &props2);
  driverInfo_ = std::string(driver.driverName) + " " + driver.driverInfo;
}

// The logical device with its one universal queue: synchronization2 and dynamic rendering on,
// the optional features bounce uses where the device has them.
void Context::createDevice(const ContextOptions& options) {
  const bool is13 = properties_.apiVersion >= VK_API_VERSION_1_3;
  std::vector<const char*> devExts{VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME};
  if (options.swapchain) devExts.push_back(VK_KHR_SWAPCHAIN_EXTENSION_NAME);
  if (!is13) {
    devExts.push_back(VK_KHR_SYNCHRONIZATION_2_EXTENSION_NAME);
    devExts.push_back(VK_KHR_DYNAMIC_RENDERING_EXTENSION_NAME);
    devExts.push_back(VK_KHR_DEPTH_STENCIL_RESOLVE_EXTENSION_NAME);
    devExts.push_back(VK_KHR_CREATE_RENDERPASS_2_EXTENSION_NAME);
  }
  VkPhysicalDeviceFeatures supported;
  vkGetPhysicalDeviceFeatures(physical_, &supported);
  VkPhysicalDeviceSynchronization2Features sync2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SYNCHRONIZATION_2_FEATURES};
  sync2.synchronization2 = VK_TRUE;
  VkPhysicalDeviceDynamicRenderingFeatures dyn{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DYNAMIC_RENDERING_FEATURES};
  dyn.dynamicRendering = VK_TRUE;
  sync2.pNext = &dyn;
  VkPhysicalDeviceFeatures2 features{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2, &sync2};
  features.features.samplerAnisotropy = supported.samplerAnisotropy;
  features.features.shaderInt64 = supported.shaderInt64;
  features.features.fragmentStoresAndAtomics = supported.fragmentStoresAndAtomics;
  features.features.shaderStorageImageWriteWithoutFormat = supported.shaderStorageImageWriteWithoutFormat;
  features.features.depthClamp = supported.depthClamp;
  features.features.imageCubeArray = supported.imageCubeArray;

  const float priority = 1.0f;
  VkDeviceQueueCreateInfo qci{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  qci.queueFamilyIndex = queueFamily_;
  qci.queueCount = 1;
  qci.pQueuePriorities = &priority;
  VkDeviceCreateInfo dci{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO, &features};
  dci.queueCreateInfoCount = 1;
  dci.pQueueCreateInfos = &qci;
  dci.enabledExtensionCount = uint32_t(devExts.size());
  dci.ppEnabledExtensionNames = devExts.data();
  BOUNCE_VK(vkCreateDevice(physical_, &dci, nullptr, &device_));
  vkGetDeviceQueue(device_, queueFamily_, 0, &queue_);
}

// Entry points that are core in 1.3 and KHR extensions in 1.2, and the debug-utils ones.
void Context::loadDeviceFunctions() {
  const bool is13 = properties_.apiVersion >= VK_API_VERSION_1_3;
  auto load = [&](const char* core, const char* khr) {
    PFN_vkVoidFunction f = is13 ? vkGetDeviceProcAddr(device_, core) : nullptr;
    if (!f) f = vkGetDeviceProcAddr(device_, khr);
    if (!f) throw Error(std::string("Vulkan device lacks entry point ") + core);
    return f;
  };
  fn_.cmdPipelineBarrier2 =
      reinterpret_cast<PFN_vkCmdPipelineBarrier2>(load("vkCmdPipelineBarrier2", "vkCmdPipelineBarrier2KHR"));
  fn_.cmdBeginRendering =
      reinterpret_cast<PFN_vkCmdBeginRendering>(load("vkCmdBeginRendering", "vkCmdBeginRenderingKHR"));
  fn_.cmdEndRendering =
      reinterpret_cast<PFN_vkCmdEndRendering>(load("vkCmdEndRendering", "vkCmdEndRenderingKHR"));
  fn_.cmdPushDescriptorSet =
      reinterpret_cast<PFN_vkCmdPushDescriptorSetKHR>(vkGetDeviceProcAddr(device_, "vkCmdPushDescriptorSetKHR"));
  if (debugUtils_) {
    fn_.cmdBeginDebugUtilsLabel = reinterpret_cast<PFN_vkCmdBeginDebugUtilsLabelEXT>(
        vkGetInstanceProcAddr(instance_, "vkCmdBeginDebugUtilsLabelEXT"));
    fn_.cmdEndDebugUtilsLabel = reinterpret_cast<PFN_vkCmdEndDebugUtilsLabelEXT>(
        vkGetInstanceProcAddr(instance_, "vkCmdEndDebugUtilsLabelEXT"));
    fn_.setDebugUtilsObjectName = reinterpret_cast<PFN_vkSetDebugUtilsObjectNameEXT>(
        vkGetInstanceProcAddr(instance_, "vkSetDebugUtilsObjectNameEXT"));
  }
}

void Context::createCommandPool() {
  VkCommandPoolCreateInfo pci{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pci.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pci.queueFamilyIndex = queueFamily_;
  BOUNCE_VK(vkCreateCommandPool(device_, &pci, nullptr, &pool_));
}

Context::~Context() {
  if (device_) {
    vkDeviceWaitIdle(device_);
    vkDestroyCommandPool(device_, pool_, nullptr);
    vkDestroyDevice(device_, nullptr);
  }
  if (messenger_) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
    destroy(instance_, messenger_, nullptr);
  }
  if (instance_) vkDestroyInstance(instance_, nullptr);
}

std::string Context::deviceDescription() const {
  return std::string(properties_.deviceName) + " [" + typeName(properties_.deviceType) + ", " + driverInfo_ +
         ", Vulkan " + std::to_string(VK_API_VERSION_MAJOR(properties_.apiVersion)) + "." +
         std::to_string(VK_API_VERSION_MINOR(properties_.apiVersion)) + "." +
         std::to_string(VK_API_VERSION_PATCH(properties_.apiVersion)) + "]";
}

size_t Context::validationMessageCount() const { return log_->count(); }

std::vector<std::string> Context::validationMessages() const { return log_->all(); }

void Context::clearValidationMessages() {
  std::lock_guard lock(log_->mutex);
  log_->messages.clear();
}

uint32_t Context::findMemoryType(uint32_t typeBits, VkMemoryPropertyFlags flags) const {
  for (uint32_t i = 0; i < memory_.memoryTypeCount; ++i)
    if ((typeBits & (1u << i)) && (memory_.memoryTypes[i].propertyFlags & flags) == flags) return i;
  throw Error("no Vulkan memory type with the requested properties");
}

void Context::submitAndWait(const std::function<void(VkCommandBuffer)>& record) const {
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = pool_;
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  VkCommandBuffer cmd;
  BOUNCE_VK(vkAllocateCommandBuffers(device_, &ai, &cmd));
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  BOUNCE_VK(vkBeginCommandBuffer(cmd, &bi));
  record(cmd);
  BOUNCE_VK(vkEndCommandBuffer(cmd));
  VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  VkFence fence;
  BOUNCE_VK(vkCreateFence(device_, &fci, nullptr, &fence));
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd;
  VkResult r = vkQueueSubmit(queue_, 1, &si, fence);
  if (r == VK_SUCCESS) r = vkWaitForFences(device_, 1, &fence, VK_TRUE, UINT64_MAX);
  vkDestroyFence(device_, fence, nullptr);
  vkFreeCommandBuffers(device_, pool_, 1, &cmd);
  BOUNCE_VK(r);
}

void Context::setName(VkObjectType type, uint64_t handle, const char* name) const {
  if (!fn_.setDebugUtilsObjectName || !name) return;
  VkDebugUtilsObjectNameInfoEXT info{VK_STRUCTURE_TYPE_DEBUG_UTILS_OBJECT_NAME_INFO_EXT};
  info.objectType = type;
  info.objectHandle = handle;
  info.pObjectName = name;
  fn_.setDebugUtilsObjectName(device_, &info);
}

void Context::beginLabel(VkCommandBuffer cmd, const char* name) const {
  if (!fn_.cmdBeginDebugUtilsLabel) return;
  VkDebugUtilsLabelEXT label{VK_STRUCTURE_TYPE_DEBUG_UTILS_LABEL_EXT};
  label.pLabelName = name;
  fn_.cmdBeginDebugUtilsLabel(cmd, &label);
}

void Context::endLabel(VkCommandBuffer cmd) const {
  if (fn_.cmdEndDebugUtilsLabel) fn_.cmdEndDebugUtilsLabel(cmd);
}

}  // namespace bounce::vk
