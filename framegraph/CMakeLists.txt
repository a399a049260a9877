# The frame graph knows Vulkan and nothing else.
bounce_library(bounce_framegraph ${CMAKE_CURRENT_SOURCE_DIR} Vulkan::Vulkan)
