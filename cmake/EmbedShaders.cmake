# canopy_embed_shaders(TARGET <target> SOURCES <glsl files...> INCLUDE_DIRS <dirs...>)
# Compiles each GLSL file to SPIR-V at build time with glslangValidator (validated by spirv-val) and
# generates a header holding it as a `const uint32_t` array named after the file
# (bake_count.comp -> bake_count_comp.h defining bake_count_comp[]). A pass includes the headers of
# its own shaders (`#include "bake_count_comp.h"`); the arrays have internal linkage.
# A depfile makes every shader rebuild when a file it includes changes.
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)

function(canopy_embed_shaders)
  cmake_parse_arguments(ARG "" "TARGET" "SOURCES;INCLUDE_DIRS" ${ARGN})
  set(out_dir "${CMAKE_CURRENT_BINARY_DIR}/spirv_${ARG_TARGET}")
  file(MAKE_DIRECTORY "${out_dir}")
  set(include_flags)
  foreach(dir IN LISTS ARG_INCLUDE_DIRS)
    get_filename_component(abs_dir "${dir}" ABSOLUTE)
    list(APPEND include_flags "-I${abs_dir}")
  endforeach()
  set(headers)
  foreach(src IN LISTS ARG_SOURCES)
    get_filename_component(abs_src "${src}" ABSOLUTE)
    get_filename_component(file_name "${src}" NAME)
    string(REPLACE "." "_" symbol "${file_name}")
    set(header "${out_dir}/${symbol}.h")
    add_custom_command(
      OUTPUT "${header}"
      COMMAND "${GLSLANG_VALIDATOR}" -V --quiet --target-env vulkan1.3 --spirv-val ${include_flags}
              --depfile "${header}.d" --vn "${symbol}" -o "${header}" "${abs_src}"
      DEPENDS "${abs_src}"
      DEPFILE "${header}.d"
      COMMENT "GLSL -> SPIR-V ${file_name}"
      VERBATIM)
    list(APPEND headers "${header}")
  endforeach()
  target_sources(${ARG_TARGET} PRIVATE ${headers})
  target_include_directories(${ARG_TARGET} PRIVATE "${out_dir}")
endfunction()
