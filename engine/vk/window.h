#pragma once
// A GLFW window with a Vulkan surface and swapchain (FIFO, resize and minimise aware).
// Headless runs never touch this file: they render into offscreen images instead.
#include <vulkan/vulkan.h>

#include <string>
#include <vector>

struct GLFWwindow;

namespace bounce::vk {

class Context;

class Window {
 public:
  Window(uint32_t width, uint32_t height, const std::string& title);
  ~Window();
  Window(const Window&) = delete;
  Window& operator=(const Window&) = delete;

  // Instance extensions the surface needs; call before creating the Context.
  static std::vector<const char*> requiredInstanceExtensions();

  GLFWwindow* handle() const { return window_; }
  bool shouldClose() const;
  void pollEvents() const;
  void waitWhileMinimised() const;   // blocks in glfwWaitEvents while the framebuffer is 0x0
  VkExtent2D framebufferExtent() const;
  void setTitle(const std::string& title) const;

 private:
  GLFWwindow* window_ = nullptr;
};

class Swapchain {
 public:
  Swapchain(const Context& ctx, const Window& window);
  ~Swapchain();
  Swapchain(const Swapchain&) = delete;
  Swapchain& operator=(const Swapchain&) = delete;

  // False when the swapchain is out of date (resize): call recreate() and try again.
  bool acquire(VkSemaphore signal, uint32_t* imageIndex);
  // False when out of date or suboptimal after presenting.
  bool present(VkSemaphore wait, uint32_t imageIndex);
  void recreate();

  VkFormat format() const { return format_; }
  VkExtent2D extent() const { return extent_; }
  uint32_t imageCount() const { return uint32_t(images_.size()); }
  VkImage image(uint32_t i) const { return images_[i]; }
  VkImageView view(uint32_t i) const { return views_[i]; }
  // One "render finished" semaphore per image: it may only be reused once that image is
  // acquired again.
  VkSemaphore renderFinished(uint32_t i) const { return renderFinished_[i]; }

 private:
  void create();
  void destroyViews();

  const Context& ctx_;
  const Window& window_;
  VkSurfaceKHR surface_ = VK_NULL_HANDLE;
  VkSwapchainKHR swapchain_ = VK_NULL_HANDLE;
  VkFormat format_ = VK_FORMAT_UNDEFINED;
  VkColorSpaceKHR colorSpace_ = VK_COLOR_SPACE_SRGB_NONLINEAR_KHR;
  VkExtent2D extent_{};
  std::vector<VkImage> images_;
  std::vector<VkImageView> views_;
  std::vector<VkSemaphore> renderFinished_;
};

}  // namespace bounce::vk
