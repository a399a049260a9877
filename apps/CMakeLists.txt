# What the apps share (command-line numbers, the progress bar).
bounce_library(bounce_apps_common ${CMAKE_CURRENT_SOURCE_DIR}/common)
add_subdirectory(walkthrough)
add_subdirectory(bench)
add_subdirectory(bake)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/reference/CMakeLists.txt)
  add_subdirectory(reference)
endif()
