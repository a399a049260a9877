# One file pair per graph node; each takes the graph and input handles, returns output handles.
bounce_library(bounce_passes ${CMAKE_CURRENT_SOURCE_DIR} bounce_engine bounce_framegraph bounce_shaders)
