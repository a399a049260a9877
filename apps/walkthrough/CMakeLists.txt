file(GLOB WALKTHROUGH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(WALKTHROUGH_SOURCES)
  add_executable(walkthrough ${WALKTHROUGH_SOURCES})
  target_link_libraries(walkthrough PRIVATE bounce_apps_common bounce_passes bounce_engine)
  # Debug builds run with the validation layer unless told otherwise (--no-validation).
  target_compile_definitions(walkthrough PRIVATE $<$<CONFIG:Debug>:BOUNCE_VALIDATION_BY_DEFAULT=1>)
endif()
