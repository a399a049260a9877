add_executable(bench main.cpp options.cpp sweep.cpp multibounce_sweep.cpp temporal_sweep.cpp local_sweep.cpp measure.cpp
  records.cpp scene_run.cpp reference_cache.cpp accuracy.cpp report.cpp)
target_link_libraries(bench PRIVATE bounce_apps_common bounce_passes bounce_engine)
execute_process(COMMAND git describe --always --dirty WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
  OUTPUT_VARIABLE BOUNCE_GIT_VERSION OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT BOUNCE_GIT_VERSION)
  set(BOUNCE_GIT_VERSION ${PROJECT_VERSION})
endif()
target_compile_definitions(bench PRIVATE BOUNCE_VERSION="${BOUNCE_GIT_VERSION}")
