# libFuzzer targets for the file loaders (issue 6). Only with -DCANOPY_FUZZ=ON and clang; build and
# run them with scripts/fuzz (which configures build-fuzz with clang and the sanitizers). The
# replay of committed crash inputs (test_fuzz_regressions) lives in stability.cmake and builds
# with any compiler.
option(CANOPY_FUZZ "Build the libFuzzer targets fuzz_gltf / fuzz_exr (clang only)" OFF)

if(CANOPY_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "CANOPY_FUZZ=ON needs clang (libFuzzer); configure with CXX=clang++ (see scripts/fuzz)")
  endif()
  set(canopy_fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)

  if(CANOPY_WITH_GLTF)
    find_package(nlohmann_json CONFIG REQUIRED)
    # canopy::gltf's sources and tinygltf compiled here, instrumented (the library target links Debian's libtinygltf).
    add_executable(fuzz_gltf
      fuzz/fuzz_gltf.cpp fuzz/fuzz_entry_gltf.cpp fuzz/tinygltf_impl.cpp ${PROJECT_SOURCE_DIR}/module/io/gltf_read.cpp
    ${PROJECT_SOURCE_DIR}/module/io/gltf_check.cpp ${PROJECT_SOURCE_DIR}/module/io/gltf_load.cpp ${PROJECT_SOURCE_DIR}/module/io/gltf_io.cpp)
    target_include_directories(fuzz_gltf PRIVATE /usr/include/stb)
    target_link_libraries(fuzz_gltf PRIVATE canopy::scene canopy::files nlohmann_json::nlohmann_json)
    # stb_image.h (Debian's, third-party) calls memcpy(NULL, src, 0) for a zero-length PNG chunk:
    # formally UB, harmless; not checked so the fuzzer keeps going (regressions/gltf/stb_png_zero_length_chunk.glb).
    set_source_files_properties(fuzz/tinygltf_impl.cpp PROPERTIES COMPILE_OPTIONS "-fno-sanitize=nonnull-attribute")
    target_compile_options(fuzz_gltf PRIVATE ${canopy_fuzz_flags})
    target_link_options(fuzz_gltf PRIVATE ${canopy_fuzz_flags})
  endif()

  if(CANOPY_WITH_EXR)
    find_package(OpenEXR CONFIG REQUIRED)
    add_executable(fuzz_exr fuzz/fuzz_exr.cpp fuzz/fuzz_entry_exr.cpp ${PROJECT_SOURCE_DIR}/module/io/exr_io.cpp)
    target_link_libraries(fuzz_exr PRIVATE canopy::canopy canopy::files OpenEXR::OpenEXR)
    target_compile_options(fuzz_exr PRIVATE ${canopy_fuzz_flags})
    target_link_options(fuzz_exr PRIVATE ${canopy_fuzz_flags})
  endif()
endif()
