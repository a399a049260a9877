# The reference renderer: the Embree path tracer (engine/pathtrace) as a command-line program.
# bounce_passes only for passes::initialCamera / initialLights (the engine's defaults); it
# creates no Vulkan device.
file(GLOB REFERENCE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(reference ${REFERENCE_SOURCES})
target_link_libraries(reference PRIVATE bounce_apps_common bounce_passes bounce_engine)
