# canopy_test_support: helpers the tests and the bench tools share (ctest/gpu_helpers.h: compute
# kernels, image upload, light-map readback, the canopy_lighting.glsl evaluator; ctest/leaf_fixtures.h:
# leaf meshes, pass/bake handles, light-map matrix; ctest/test_scenes.h: the hand-made test tree and quads;
# ctest/aov_reference.h: a scene's casters for the exact ray cast and the error of a frame's V against it).
# No gtest, so the bench tools can link it.
add_library(canopy_test_support STATIC ${CMAKE_CURRENT_LIST_DIR}/gpu_helpers.cpp ${CMAKE_CURRENT_LIST_DIR}/leaf_fixtures.cpp
  ${CMAKE_CURRENT_LIST_DIR}/test_scenes.cpp ${CMAKE_CURRENT_LIST_DIR}/aov_reference.cpp)
target_include_directories(canopy_test_support PUBLIC ${CMAKE_CURRENT_LIST_DIR})
target_link_libraries(canopy_test_support PUBLIC canopy_sample_host canopy::canopy canopy::scene canopy_reference glm::glm)
target_compile_options(canopy_test_support PRIVATE ${CANOPY_WARNINGS})
canopy_embed_shaders(TARGET canopy_test_support
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/glsl/lighting_eval.comp ${CMAKE_CURRENT_LIST_DIR}/glsl/cascade_eval.comp
  INCLUDE_DIRS ${PROJECT_SOURCE_DIR}/glsl ${PROJECT_SOURCE_DIR}/include)
