# All dependencies come from Debian bookworm packages (scripts/setup.sh installs them).
# Debian's CMake configs for OpenColorIO and OpenSubdiv do not work (OCIO's resolves wrong
# paths, OpenSubdiv's names static libraries that are not shipped): both are found by hand
# below; glslang is static only.
find_package(Vulkan REQUIRED)
find_package(glslang CONFIG REQUIRED)
find_package(glfw3 REQUIRED)
find_package(glm REQUIRED)
find_package(embree 3 REQUIRED)
find_package(TinyGLTF REQUIRED)
find_package(TBB REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
# Debian's OpenColorIO CMake config resolves wrong paths: use pkg-config.
pkg_check_modules(OCIO REQUIRED IMPORTED_TARGET OpenColorIO)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
# Dense linear algebra for the transport matrix (sgemm, LU): Debian's OpenBLAS (pthreads
# build) and LAPACKE.
pkg_check_modules(OPENBLAS REQUIRED IMPORTED_TARGET openblas)
pkg_check_modules(LAPACKE REQUIRED IMPORTED_TARGET lapacke)

# Debian's OpenSubdivTargets.cmake names static libraries that are not shipped.
find_path(OSD_INCLUDE_DIR opensubdiv/version.h REQUIRED)
find_library(OSD_CPU_LIBRARY osdCPU REQUIRED)
add_library(bounce_opensubdiv INTERFACE)
target_include_directories(bounce_opensubdiv INTERFACE ${OSD_INCLUDE_DIR})
target_link_libraries(bounce_opensubdiv INTERFACE ${OSD_CPU_LIBRARY})

find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)

# bounce_library(NAME DIR deps...): a static library of DIR/*.cpp (an interface library while
# DIR has no sources yet), with the repository root as include root.
function(bounce_library name dir)
  file(GLOB sources CONFIGURE_DEPENDS ${dir}/*.cpp)
  if(sources)
    add_library(${name} STATIC ${sources})
    target_include_directories(${name} PUBLIC ${CMAKE_SOURCE_DIR})
    target_link_libraries(${name} PUBLIC ${ARGN})
  else()
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${CMAKE_SOURCE_DIR})
    target_link_libraries(${name} INTERFACE ${ARGN})
  endif()
endfunction()
