// Device creation on lavapipe (or any GPU) and the requirement check.
#include <gtest/gtest.h>

#include "engine/error.h"
#include "engine/vk/resources.h"
#include "tests/support/vulkan_test.h"

using namespace bounce;

class ContextTest : public test::VulkanTest {};

TEST_F(ContextTest, CreatesDeviceWithValidationAndRoundTripsABuffer) {
  EXPECT_NE(ctx().device(), VK_NULL_HANDLE);
  EXPECT_FALSE(ctx().deviceDescription().empty());
  std::vector<uint32_t> data(1024);
  for (uint32_t i = 0; i < data.size(); ++i) data[i] = i * 2654435761u;
  vk::Buffer gpu(ctx(), data.size() * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::DeviceLocal, "roundtrip");
  gpu.upload(data.data(), data.size() * 4);
  // Copy on the GPU into a second buffer and read that back.
  vk::Buffer copy(ctx(), data.size() * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::DeviceLocal, "copy");
  ctx().submitAndWait([&](VkCommandBuffer cmd) {
    VkBufferCopy region{0, 0, data.size() * 4};
    vkCmdCopyBuffer(cmd, gpu.buffer, copy.buffer, 1, &region);
  });
  std::vector<uint32_t> back(data.size());
  copy.download(back.data(), back.size() * 4);
  EXPECT_EQ(back, data);
}

TEST_F(ContextTest, UploadsAMipmappedTexture) {
  std::vector<uint8_t> px(64 * 32 * 4, 200);
  vk::Image tex = vk::createTexture2D(ctx(), px.data(), 64, 32, VK_FORMAT_R8G8B8A8_SRGB, "tex");
  EXPECT_EQ(tex.mips, 7u);
}

TEST(ContextRequirements, NamesEveryMissingFeature) {
  vk::DeviceCapabilities caps;
  caps.name = "Old GPU";
  caps.apiVersion = VK_API_VERSION_1_1;
  caps.graphicsComputeQueue = true;
  const auto missing = vk::missingRequirements(caps, /*needSwapchain=*/true);
  ASSERT_EQ(missing.size(), 5u);
  EXPECT_NE(missing[0].find("Vulkan 1.2"), std::string::npos);
  EXPECT_NE(missing[1].find("synchronization2"), std::string::npos);
  EXPECT_NE(missing[2].find("dynamicRendering"), std::string::npos);
  EXPECT_NE(missing[3].find("VK_KHR_push_descriptor"), std::string::npos);
  EXPECT_NE(missing[4].find("VK_KHR_swapchain"), std::string::npos);
  for (const auto& m : missing) EXPECT_EQ(m.rfind("Old GPU: missing", 0), 0u) << m;
}

TEST(ContextRequirements, AcceptsACompleteDevice) {
  vk::DeviceCapabilities caps{"Good GPU", VK_API_VERSION_1_3, true, true, true, true, true, true};
  EXPECT_TRUE(vk::missingRequirements(caps, true).empty());
}

TEST(ContextDevices, OutOfRangeDeviceIndexIsAClearError) {
  vk::ContextOptions options;
  options.deviceIndex = 99;
  try {
    vk::Context ctx(options);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--device 99 is out of range"), std::string::npos) << e.what();
  }
}
