file(GLOB BAKE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(bake ${BAKE_SOURCES})
# The bake needs the scene, the bake stages and the patch store's bake (engine/local): no
# Vulkan, no passes.
target_link_libraries(bake PRIVATE bounce_apps_common bounce_engine_bake bounce_engine_local bounce_engine_scene
  Threads::Threads)
