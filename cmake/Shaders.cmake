# bounce_add_shaders(TARGET files...): compiles GLSL to SPIR-V at build time and wraps each
# module in a header "<name>_<stage>.spv.h" defining `spv_<name>_<stage>` (uint32_t array).
# glslangValidator reports errors as "ERROR: <file>:<line>: ..." and the build fails.
function(bounce_add_shaders target)
  set(out_dir ${CMAKE_BINARY_DIR}/generated/shaders)
  file(MAKE_DIRECTORY ${out_dir})
  set(headers)
  foreach(src ${ARGN})
    get_filename_component(name ${src} NAME_WE)
    get_filename_component(ext ${src} EXT)
    string(SUBSTRING ${ext} 1 -1 stage)
    set(var spv_${name}_${stage})
    set(header ${out_dir}/${name}_${stage}.spv.h)
    add_custom_command(
      OUTPUT ${header}
      COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.2 -g0
              -I${CMAKE_SOURCE_DIR}/shaders --vn ${var} --depfile ${header}.d -o ${header} ${src}
      DEPENDS ${src}
      DEPFILE ${header}.d
      COMMENT "GLSL -> SPIR-V ${name}.${stage}"
      VERBATIM)
    list(APPEND headers ${header})
  endforeach()
  add_custom_target(${target}_spirv DEPENDS ${headers})
  add_library(${target} INTERFACE)
  add_dependencies(${target} ${target}_spirv)
  target_include_directories(${target} INTERFACE ${out_dir} ${CMAKE_SOURCE_DIR}/shaders)
endfunction()
