# Stiff and extreme cases (issue 6, label `stability`); every case is listed in
# docs/stability-cases.md with what it checks and the error measured.
#   test_stiff_eq    : Eq. 3 (CPU) at extreme exponents, transparencies, counts and references.
#   test_stiff_light : canopy_lighting.glsl on the GPU (the shared evaluator, ctest/glsl/lighting_eval.comp)
#                      + the light pass (scales, a 10^6-leaf column, a 10^6-leaf procedural tree,
#                      boundaries, degenerate input).
#   test_stiff_bake  : the bake at scales 1e-3..1e4 with sub-texel leaves, boundaries, ties, degenerate input.
canopy_add_test(NAME test_stiff_eq SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_stiff_eq.cpp LABELS stability)
canopy_add_test(NAME test_stiff_light SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_stiff_light.cpp ${CMAKE_CURRENT_LIST_DIR}/light_map_compare.cpp
  LIBS canopy_reference canopy_test_support GPU LABELS stability TIMEOUT 300)
canopy_add_test(NAME test_stiff_bake SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_stiff_bake.cpp
  LIBS canopy_reference canopy_test_support GPU LABELS stability TIMEOUT 300)
