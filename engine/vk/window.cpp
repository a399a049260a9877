#include "engine/vk/window.h"

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>

#include <algorithm>

#include "engine/vk/check.h"
#include "engine/vk/context.h"

namespace bounce::vk {
namespace {

void ensureGlfw() {
  static bool initialised = [] {
    if (!glfwInit()) {
      const char* desc = nullptr;
      glfwGetError(&desc);
      throw Error(std::string("cannot open a window (GLFW: ") + (desc ? desc : "init failed") +
                  "); use --headless, or run under Xvfb");
    }
    std::atexit(glfwTerminate);
    return true;
  }();
  (void)initialised;
}

}  // namespace

Window::Window(uint32_t width, uint32_t height, const std::string& title) {
  ensureGlfw();
  if (!glfwVulkanSupported()) throw Error("GLFW reports no Vulkan loader for windows");
  glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
  glfwWindowHint(GLFW_RESIZABLE, GLFW_TRUE);
  window_ = glfwCreateWindow(int(width), int(height), title.c_str(), nullptr, nullptr);
  if (!window_) {
    const char* desc = nullptr;
    glfwGetError(&desc);
    throw Error(std::string("cannot create a window: ") + (desc ? desc : "unknown GLFW error"));
  }
}

Window::~Window() {
  if (window_) glfwDestroyWindow(window_);
}

std::vector<const char*> Window::requiredInstanceExtensions() {
  ensureGlfw();
  uint32_t count = 0;
  const char** names = glfwGetRequiredInstanceExtensions(&count);
  if (!names) throw Error("GLFW found no Vulkan surface extensions for this display");
  return {names, names + count};
}

bool Window::shouldClose() const { return glfwWindowShouldClose(window_); }
void Window::pollEvents() const { glfwPollEvents(); }

void Window::waitWhileMinimised() const {
  for (VkExtent2D e = framebufferExtent(); (e.width == 0 || e.height == 0) && !shouldClose();
       e = framebufferExtent())
    glfwWaitEvents();
}

VkExtent2D Window::framebufferExtent() const {
  int w = 0, h = 0;
  glfwGetFramebufferSize(window_, &w, &h);
  return {uint32_t(std::max(w, 0)), uint32_t(std::max(h, 0))};
}

void Window::setTitle(const std::string& title) const { glfwSetWindowTitle(window_, title.c_str()); }

// ---------------------------------------------------------------- Swapchain

Swapchain::Swapchain(const Context& ctx, const Window& window) : ctx_(ctx), window_(window) {
  BOUNCE_VK(glfwCreateWindowSurface(ctx.instance(), window.handle(), nullptr, &surface_));
  VkBool32 supported = VK_FALSE;
  vkGetPhysicalDeviceSurfaceSupportKHR(ctx.physicalDevice(), ctx.queueFamily(), surface_, &supported);
  if (!supported) throw Error(std::string(ctx.properties().deviceName) + " cannot present to this window");
  create();
}

Swapchain::~Swapchain() {
  vkDeviceWaitIdle(ctx_.device());
  destroyViews();
  if (swapchain_) vkDestroySwapchainKHR(ctx_.device(), swapchain_, nullptr);
  if (surface_) vkDestroySurfaceKHR(ctx_.instance(), surface_, nullptr);
}

void Swapchain::destroyViews() {
  for (VkImageView v : views_) vkDestroyImageView(ctx_.device(), v, nullptr);
  for (VkSemaphore s : renderFinished_) vkDestroySemaphore(ctx_.device(), s, nullptr);
  views_.clear();
  renderFinished_.clear();
}

void Swapchain::create() {
  VkPhysicalDevice pd = ctx_.physicalDevice();
  VkSurfaceCapabilitiesKHR caps;
  BOUNCE_VK(vkGetPhysicalDeviceSurfaceCapabilitiesKHR(pd, surface_, &caps));
  uint32_t count = 0;
  vkGetPhysicalDeviceSurfaceFormatsKHR(pd, surface_, &count, nullptr);
  std::vector<VkSurfaceFormatKHR> formats(count);
  vkGetPhysicalDeviceSurfaceFormatsKHR(pd, surface_, &count, formats.data());
  if (formats.empty()) throw Error("the window surface offers no formats");
  // The display pass writes display-encoded values (OpenColorIO already applied the sRGB
  // curve), so a UNORM swapchain is wanted: an _SRGB one would encode twice.
  VkSurfaceFormatKHR chosen = formats[0];
  for (const auto& f : formats)
    if ((f.format == VK_FORMAT_B8G8R8A8_UNORM || f.format == VK_FORMAT_R8G8B8A8_UNORM) &&
        f.colorSpace == VK_COLOR_SPACE_SRGB_NONLINEAR_KHR) {
      chosen = f;
      break;
    }
  format_ = chosen.format;
  colorSpace_ = chosen.colorSpace;
  extent_ = caps.currentExtent;
  if (extent_.width == UINT32_MAX) {
    const VkExtent2D fb = window_.framebufferExtent();
    extent_.width = std::clamp(fb.width, caps.minImageExtent.width, caps.maxImageExtent.width);
    extent_.height = std::clamp(fb.height, caps.minImageExtent.height, caps.maxImageExtent.height);
  }
  uint32_t imageCount = caps.minImageCount + 1;
  if (caps.maxImageCount) imageCount = std::min(imageCount, caps.maxImageCount);

  VkSwapchainCreateInfoKHR ci{VK_STRUCTURE_TYPE_SWAPCHAIN_CREATE_INFO_KHR};
  ci.surface = surface_;
  ci.minImageCount = imageCount;
  ci.imageFormat = format_;
  ci.imageColorSpace = colorSpace_;
  ci.imageExtent = extent_;
  ci.imageArrayLayers = 1;
  ci.imageUsage = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;
  ci.imageSharingMode = VK_SHARING_MODE_EXCLUSIVE;
  ci.preTransform = caps.currentTransform;
  ci.compositeAlpha = VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR;
  ci.presentMode = VK_PRESENT_MODE_FIFO_KHR;  // always available; no tearing
  ci.clipped = VK_TRUE;
  ci.oldSwapchain = swapchain_;
  VkSwapchainKHR next;
  BOUNCE_VK(vkCreateSwapchainKHR(ctx_.device(), &ci, nullptr, &next));
  if (swapchain_) vkDestroySwapchainKHR(ctx_.device(), swapchain_, nullptr);
  swapchain_ = next;

  vkGetSwapchainImagesKHR(ctx_.device(), swapchain_, &count, nullptr);
  images_.resize(count);
  vkGetSwapchainImagesKHR(ctx_.device(), swapchain_, &count, images_.data());
  for (VkImage img : images_) {
    VkImageViewCreateInfo vi{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    vi.image = img;
    vi.viewType = VK_IMAGE_VIEW_TYPE_2D;
    vi.format = format_;
    vi.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    VkImageView view;
    BOUNCE_VK(vkCreateImageView(ctx_.device(), &vi, nullptr, &view));
    views_.push_back(view);
    VkSemaphoreCreateInfo si{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
    VkSemaphore sem;
    BOUNCE_VK(vkCreateSemaphore(ctx_.device(), &si, nullptr, &sem));
    renderFinished_.push_back(sem);
  }
}

void Swapchain::recreate() {
  window_.waitWhileMinimised();
  vkDeviceWaitIdle(ctx_.device());
  destroyViews();
  create();
}

bool Swapchain::acquire(VkSemaphore signal, uint32_t* imageIndex) {
  VkResult r = vkAcquireNextImageKHR(ctx_.device(), swapchain_, UINT64_MAX, signal, VK_NULL_HANDLE, imageIndex);
  if (r == VK_ERROR_OUT_OF_DATE_KHR) return false;
  if (r != VK_SUBOPTIMAL_KHR) BOUNCE_VK(r);
  return true;
}

bool Swapchain::present(VkSemaphore wait, uint32_t imageIndex) {
  VkPresentInfoKHR pi{VK_STRUCTURE_TYPE_PRESENT_INFO_KHR};
  pi.waitSemaphoreCount = 1;
  pi.pWaitSemaphores = &wait;
  pi.swapchainCount = 1;
  pi.pSwapchains = &swapchain_;
  pi.pImageIndices = &imageIndex;
  VkResult r = vkQueuePresentKHR(ctx_.queue(), &pi);
  if (r == VK_ERROR_OUT_OF_DATE_KHR || r == VK_SUBOPTIMAL_KHR) return false;
  BOUNCE_VK(r);
  return true;
}

}  // namespace bounce::vk
