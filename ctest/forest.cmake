# Forests (issue 13): foliage meshes, instanced light passes and cascaded light maps, against the
# reference ray caster for instanced scenes (ctest/reference/instanced_scene.h); the shading include
# glsl/canopy_cascades.glsl evaluated on the GPU by a test-only compute shader (glsl/cascade_eval.comp).
canopy_add_test(NAME test_forest_light SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_forest_light.cpp
  LIBS canopy_reference canopy_test_support GPU)
canopy_embed_shaders(TARGET test_forest_light
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/glsl/cascade_eval.comp
  INCLUDE_DIRS ${PROJECT_SOURCE_DIR}/glsl ${PROJECT_SOURCE_DIR}/include)
