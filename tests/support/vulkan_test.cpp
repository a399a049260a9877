#include "tests/support/vulkan_test.h"

#include <filesystem>

namespace bounce::test {

void VulkanTest::SetUp() {
  log_ = std::make_shared<vk::MessageLog>();
  vk::ContextOptions options;
  options.validation = true;
  options.log = log_;
  ctx_ = std::make_unique<vk::Context>(options);
}

void VulkanTest::destroyContext() { ctx_.reset(); }

void VulkanTest::TearDown() {
  destroyContext();
  const auto messages = log_->all();
  EXPECT_EQ(messages.size(), 0u) << "validation messages were raised";
  for (const auto& m : messages) ADD_FAILURE() << m;
}

std::string sharedPath(const char* relative) {
  const std::filesystem::path p = std::filesystem::path(BOUNCE_SHARED_DIR) / relative;
  return std::filesystem::exists(p) ? p.string() : std::string();
}

}  // namespace bounce::test
