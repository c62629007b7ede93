# Light-space pass (paper sect. 3.2-3.3) and the shading include glsl/canopy_lighting.glsl.
canopy_add_test(NAME test_light_pass SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_light_pass.cpp
  LIBS canopy_reference GPU)

# canopy_lighting.glsl evaluated on the GPU by a test-only compute shader.
canopy_add_test(NAME test_lighting_math SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_lighting_math.cpp GPU)
canopy_embed_shaders(TARGET test_lighting_math
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/glsl/lighting_eval.comp
  INCLUDE_DIRS ${PROJECT_SOURCE_DIR}/glsl ${PROJECT_SOURCE_DIR}/include)
