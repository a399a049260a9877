#pragma once
// Readback node: copies an image (tightly packed, mip 0, layer 0) into a host-visible buffer
// the caller owns and reads after the frame's fence. Used by headless runs and tests.
#include "framegraph/graph.h"

namespace bounce::passes {

// `hostBuffer` must hold width * height * bytesPerPixel bytes.
void addReadback(fg::Graph& graph, const char* name, fg::ImageHandle image, VkBuffer hostBuffer,
                 VkDeviceSize bytes);

}  // namespace bounce::passes
