find_package(GTest REQUIRED)
include(GoogleTest)

# Suites (CTest labels), one folder each; every .cpp file is one test executable:
#   unit    - no GPU (tests/unit)
#   vulkan  - lavapipe with the validation layer; any validation message fails (tests/vulkan)
#   scene   - whole scenes and frames (tests/scene)
bounce_library(bounce_test_support ${CMAKE_CURRENT_SOURCE_DIR}/support bounce_passes bounce_engine GTest::gtest)
get_target_property(support_type bounce_test_support TYPE)
if(support_type STREQUAL "INTERFACE_LIBRARY")
  set(support_scope INTERFACE)
else()
  set(support_scope PUBLIC)
endif()
target_compile_definitions(bounce_test_support ${support_scope}
  BOUNCE_SHARED_DIR="${CMAKE_SOURCE_DIR}/../shared"
  BOUNCE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

foreach(suite unit vulkan scene)
  file(GLOB suite_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${suite}/*.cpp)
  foreach(src ${suite_sources})
    get_filename_component(name ${src} NAME_WE)
    add_executable(test_${name} ${src})
    target_link_libraries(test_${name} PRIVATE bounce_test_support bounce_shaders GTest::gtest_main)
    gtest_discover_tests(test_${name}
      PROPERTIES LABELS ${suite} ENVIRONMENT "MESA_SHADER_CACHE_DIR=${CMAKE_BINARY_DIR}/mesa-cache"
      DISCOVERY_TIMEOUT 60)
  endforeach()
endforeach()
