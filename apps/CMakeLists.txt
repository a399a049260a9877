# What the apps share: the parse loop, the bake flags, main()'s exit codes, the progress bar.
# The shared bake flags parse into bake::BakeParams: the library links the bake module (no
# Vulkan; an app that takes no bake flag, the reference, uses none of it).
bounce_library(bounce_apps_common ${CMAKE_CURRENT_SOURCE_DIR}/common bounce_engine_bake)
add_subdirectory(walkthrough)
add_subdirectory(bench)
add_subdirectory(bake)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/reference/CMakeLists.txt)
  add_subdirectory(reference)
endif()
