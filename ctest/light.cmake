# Light-space pass (paper sect. 3.2-3.3) and the shading include glsl/canopy_lighting.glsl.
canopy_add_test(NAME test_light_pass SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_light_pass.cpp ${CMAKE_CURRENT_LIST_DIR}/light_map_compare.cpp
  LIBS canopy_reference canopy_test_support GPU)

# canopy_lighting.glsl evaluated on the GPU by a test-only compute shader (glsl/lighting_eval.comp,
# embedded in canopy_test_support with its evaluator, see ctest/support.cmake).
canopy_add_test(NAME test_lighting_math SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_lighting_math.cpp
  LIBS canopy_test_support GPU)
