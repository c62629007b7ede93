# host::specializeSpirv (samples/common/spirv_specialize.h), which freezes the renderer's main-pass
# constants before the driver compiles it: CPU, against a probe shader's known branches.
canopy_add_test(NAME test_spirv_specialize SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_spirv_specialize.cpp)
canopy_embed_shaders(TARGET test_spirv_specialize
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/glsl/specialize_probe.frag INCLUDE_DIRS ${PROJECT_SOURCE_DIR}/glsl)
