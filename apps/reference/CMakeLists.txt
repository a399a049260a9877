# The reference renderer: the Embree path tracer (engine/pathtrace) as a command-line program.
# It links no Vulkan: the scene's default camera and lights come from engine/camera
# (scene_view.h), the display transform from engine/colour (OpenColorIO on the CPU).
file(GLOB REFERENCE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(reference ${REFERENCE_SOURCES})
target_link_libraries(reference PRIVATE bounce_apps_common bounce_engine_pathtrace bounce_engine_camera
  bounce_engine_colour bounce_engine_image bounce_engine_scene Threads::Threads)
