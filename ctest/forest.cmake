# Forests (issue 13): foliage meshes, instanced light passes and cascaded light maps, against the
# reference ray caster for instanced scenes (ctest/reference/instanced_scene.h); the shading include
# glsl/canopy_cascades.glsl evaluated on the GPU by a test-only compute shader (glsl/cascade_eval.comp).
# By idea (shared helpers in forest_light_helpers.h): the maps against the reference, every encoding,
# the shading include.
foreach(forest_test IN ITEMS test_forest_light test_forest_light_encodings test_forest_light_shading)
  canopy_add_test(NAME ${forest_test} SOURCES ${CMAKE_CURRENT_LIST_DIR}/${forest_test}.cpp
    ${CMAKE_CURRENT_LIST_DIR}/light_map_compare.cpp
    LIBS canopy_reference canopy_test_support GPU LABELS stability)
  canopy_embed_shaders(TARGET ${forest_test}
    SOURCES ${CMAKE_CURRENT_LIST_DIR}/glsl/cascade_eval.comp ${CMAKE_CURRENT_LIST_DIR}/glsl/cascade_eval_stencil.comp
    INCLUDE_DIRS ${PROJECT_SOURCE_DIR}/glsl ${PROJECT_SOURCE_DIR}/include)
endforeach()

# The cascades' split rule (canopy::cascadeSplitDistance, CascadeCamera::innerCascadesReach) against
# hand-worked values; CPU only.
canopy_add_test(NAME test_cascade_splits SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_cascade_splits.cpp LABELS stability)

# canopy_bench_forest (ctest/bench): light-pass time and memory against the instance count for a fixed
# camera, and the error several crowns on one light ray add to the self-shadowing estimate (--crowns).
# forest_bench_smoke runs it tiny under validation and checks the form of its output only.
add_test(NAME forest_bench_smoke
  COMMAND ${CMAKE_COMMAND} -DBENCH=$<TARGET_FILE:canopy_bench_forest> -P ${CANOPY_BENCH_DIR}/forest_smoke.cmake)
set_tests_properties(forest_bench_smoke PROPERTIES
  ENVIRONMENT "${CANOPY_TEST_ENV};CANOPY_VALIDATION=1"
  LABELS "gpu;bench"
  TIMEOUT 300
  SKIP_REGULAR_EXPRESSION "CANOPY_NO_DEVICE")
