find_package(GTest REQUIRED)
include(GoogleTest)

# Shaders that only tests use (the frame graph's own tests), kept out of the product's shaders/.
file(GLOB BOUNCE_TEST_SHADER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/shaders/*.comp)
bounce_add_shaders(bounce_test_shaders ${BOUNCE_TEST_SHADER_SOURCES})

# Suites (CTest labels), one folder each; every .cpp file is one test executable:
#   unit    - no GPU (tests/unit)
#   vulkan  - lavapipe with the validation layer; any validation message fails (tests/vulkan)
#   scene   - whole scenes and frames (tests/scene)
#   gi      - radiosity bake and GI passes: furnace, stability, GPU vs CPU reference (tests/gi)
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

foreach(suite unit vulkan scene gi)
  file(GLOB suite_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${suite}/*.cpp)
  foreach(src ${suite_sources})
    get_filename_component(name ${src} NAME_WE)
    add_executable(test_${name} ${src})
    target_link_libraries(test_${name} PRIVATE bounce_test_support bounce_shaders bounce_test_shaders GTest::gtest_main)
    gtest_discover_tests(test_${name}
      PROPERTIES LABELS ${suite} ENVIRONMENT "MESA_SHADER_CACHE_DIR=${CMAKE_BINARY_DIR}/mesa-cache"
      DISCOVERY_TIMEOUT 60)
  endforeach()
endforeach()

# The apps' command-line parser (apps/common) under test; its library is defined here when the
# apps are not built.
if(NOT TARGET bounce_apps_common)
  bounce_library(bounce_apps_common ${CMAKE_SOURCE_DIR}/apps/common bounce_engine_bake)
endif()
target_link_libraries(test_cli PRIVATE bounce_apps_common)

# The walkthrough app end to end (label app): its command line, bad input, a headless run
# with a camera path and a profile, and a window with a swapchain under Xvfb.
if(TARGET walkthrough)
  set(wt $<TARGET_FILE:walkthrough>)
  set(app_out ${CMAKE_BINARY_DIR}/test-app)
  add_test(NAME app.help COMMAND ${wt} --help)
  set_tests_properties(app.help PROPERTIES LABELS app PASS_REGULAR_EXPRESSION "usage: walkthrough")
  add_test(NAME app.bad_size COMMAND ${wt} --headless --size 0x5)
  set_tests_properties(app.bad_size PROPERTIES LABELS app
    PASS_REGULAR_EXPRESSION "error: --size 0: expected a number in 1\\.\\.16384")
  add_test(NAME app.unknown_option COMMAND ${wt} --frobnicate)
  set_tests_properties(app.unknown_option PROPERTIES LABELS app
    PASS_REGULAR_EXPRESSION "error: unknown option --frobnicate")
  add_test(NAME app.missing_scene COMMAND ${wt} --headless --scene ${app_out}/no-such-scene.gltf)
  set_tests_properties(app.missing_scene PROPERTIES LABELS app
    PASS_REGULAR_EXPRESSION "error: .*no-such-scene\\.gltf")
  add_test(NAME app.bad_camera_path COMMAND ${wt} --headless --camera-path ${CMAKE_SOURCE_DIR}/content/cornell-box.gltf)
  set_tests_properties(app.bad_camera_path PROPERTIES LABELS app
    PASS_REGULAR_EXPRESSION "error: .*cornell-box\\.gltf")
  add_test(NAME app.headless_cornell COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/app/headless_cornell.sh ${wt}
    ${app_out}/headless ${CMAKE_SOURCE_DIR}/content/camera-paths/cornell-orbit.json)
  set_tests_properties(app.headless_cornell PROPERTIES LABELS app)
  find_program(XVFB_RUN xvfb-run)
  if(XVFB_RUN)
    add_test(NAME app.window_xvfb COMMAND ${XVFB_RUN} -a -s "-screen 0 1024x768x24"
      bash ${CMAKE_CURRENT_SOURCE_DIR}/app/window.sh ${wt} ${app_out}/window)
    set_tests_properties(app.window_xvfb PROPERTIES LABELS app TIMEOUT 300)
  endif()
endif()

# The bake command end to end: bake, reuse, stale and corrupt files rebuilt, Ctrl-C, bad input.
if(TARGET bake)
  add_test(NAME app.bake COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/app/bake.sh $<TARGET_FILE:bake>
    ${CMAKE_BINARY_DIR}/test-app/bake)
  set_tests_properties(app.bake PROPERTIES LABELS app TIMEOUT 300)
endif()

# The accuracy-vs-time sweep on a tiny bake and reference: records with every field
# docs/bench-records.md names, CSV, HTML report, reference cache.
if(TARGET bench)
  add_test(NAME app.bench COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/app/bench.sh $<TARGET_FILE:bench>
    ${CMAKE_BINARY_DIR}/test-app/bench)
  set_tests_properties(app.bench PROPERTIES LABELS app TIMEOUT 300)
endif()

# The CPU-only programs (the path tracer, the bake) link no Vulkan.
if(TARGET reference AND TARGET bake)
  add_test(NAME app.cpu_programs_link_no_vulkan COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/app/links_no_vulkan.sh
    $<TARGET_FILE:reference> $<TARGET_FILE:bake>)
  set_tests_properties(app.cpu_programs_link_no_vulkan PROPERTIES LABELS app)
endif()
