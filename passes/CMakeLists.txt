# One class per graph node family; each takes the graph and input handles, returns output
# handles. The standard frame's passes sit here, each GI method's nodes in a folder of their own.
bounce_library(bounce_passes ${CMAKE_CURRENT_SOURCE_DIR} bounce_engine bounce_framegraph bounce_shaders)
foreach(method radiosity local_matrix)
  file(GLOB method_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${method}/*.cpp)
  target_sources(bounce_passes PRIVATE ${method_sources})
endforeach()
