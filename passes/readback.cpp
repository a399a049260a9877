#include "passes/readback.h"

#include "engine/vk/resources.h"

namespace bounce::passes {

void addReadback(fg::Graph& graph, const char* name, fg::ImageHandle image, VkBuffer hostBuffer,
                 VkDeviceSize bytes) {
  const fg::BufferHandle host =
      graph.importBuffer(name, hostBuffer, {bytes}, fg::Access::None, fg::Access::HostRead);
  struct Data {
    fg::ImageHandle image;
    fg::BufferHandle host;
  };
  graph.addPass<Data>(
      std::string("readback ") + name,
      [&](fg::PassBuilder& b, Data& d) {
        d.image = b.read(image, fg::Access::TransferSrc);
        d.host = b.write(host, fg::Access::TransferDst);
      },
      [](const Data& d, fg::PassContext& pc) {
        const fg::ImageDesc& desc = pc.desc(d.image);
        VkBufferImageCopy region{};
        region.imageSubresource = {vk::aspectOf(desc.format), 0, 0, 1};
        region.imageExtent = {desc.extent.width, desc.extent.height, 1};
        vkCmdCopyImageToBuffer(pc.cmd, pc.image(d.image), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, pc.buffer(d.host), 1,
                               &region);
      });
}

}  // namespace bounce::passes
