#pragma once
// Fixture for tests that run on a real Vulkan device (lavapipe in CI) with the Khronos
// validation layer and synchronization validation. Any validation message - including one
// raised while the device is destroyed - fails the test.
#include <gtest/gtest.h>

#include <memory>

#include "engine/vk/context.h"

namespace bounce::test {

class VulkanTest : public ::testing::Test {
 protected:
  void SetUp() override;
  void TearDown() override;
  vk::Context& ctx() { return *ctx_; }
  // Destroys the context now (e.g. to check destruction-time messages mid-test).
  void destroyContext();

 private:
  std::shared_ptr<vk::MessageLog> log_;
  std::unique_ptr<vk::Context> ctx_;
};

// Path of a file in ../shared, or empty when that folder is absent (a user's fresh checkout).
std::string sharedPath(const char* relative);

}  // namespace bounce::test
