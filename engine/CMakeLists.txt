# One static library per folder of engine/ (vk, scene, colour, image, profile, ...), so each
# purpose builds and links on its own; bounce_engine bundles them all.
set(ENGINE_COMMON_DEFS GLM_FORCE_DEPTH_ZERO_TO_ONE GLM_FORCE_RADIANS GLM_ENABLE_EXPERIMENTAL
    BOUNCE_SOURCE_DIR="${CMAKE_SOURCE_DIR}" BOUNCE_CONTENT_DIR="${CMAKE_SOURCE_DIR}/content")

function(bounce_engine_module name)
  bounce_library(bounce_engine_${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name} ${ARGN})
  get_target_property(type bounce_engine_${name} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    target_compile_definitions(bounce_engine_${name} INTERFACE ${ENGINE_COMMON_DEFS})
  else()
    target_compile_definitions(bounce_engine_${name} PUBLIC ${ENGINE_COMMON_DEFS})
  endif()
endfunction()

bounce_engine_module(vk Vulkan::Vulkan glm::glm glfw
  glslang::glslang glslang::SPIRV glslang::glslang-default-resource-limits)
bounce_engine_module(image PkgConfig::STB OpenEXR::OpenEXR)
bounce_engine_module(scene glm::glm TinyGLTF::TinyGLTF PkgConfig::STB)
bounce_engine_module(colour PkgConfig::OCIO)
bounce_engine_module(profile glm::glm)
bounce_engine_module(camera glm::glm bounce_engine_scene)
bounce_engine_module(render bounce_engine_vk bounce_engine_scene)
bounce_engine_module(metrics glm::glm bounce_engine_image)
bounce_engine_module(pathtrace bounce_engine_scene bounce_engine_camera bounce_engine_image embree TBB::tbb)
bounce_engine_module(bake bounce_engine_scene embree TBB::tbb bounce_opensubdiv
  PkgConfig::OPENBLAS PkgConfig::LAPACKE)
# The local matrix's CPU side: the scene-wide patch store, the local set, the exact updates of
# the local operator (docs/radiosity.md, "The local matrix").
bounce_engine_module(local bounce_engine_bake PkgConfig::OPENBLAS PkgConfig::LAPACKE Threads::Threads)

add_library(bounce_engine INTERFACE)
target_link_libraries(bounce_engine INTERFACE
  bounce_engine_vk bounce_engine_image bounce_engine_scene bounce_engine_colour
  bounce_engine_profile bounce_engine_camera bounce_engine_render bounce_engine_bake bounce_engine_local bounce_engine_metrics bounce_engine_pathtrace bounce_framegraph Threads::Threads)
