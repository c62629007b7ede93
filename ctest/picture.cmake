# The picture against a path tracer (issue 23, docs/picture.md): the reference path tracer of
# ctest/reference/path_tracer.h against analytic answers (CPU only, no device).
# canopy_path_scene: a scene model as the path tracer sees it (textures, COLOR_0; ctest/path_scene.h).
add_library(canopy_path_scene STATIC ${CMAKE_CURRENT_LIST_DIR}/path_scene.cpp)
target_include_directories(canopy_path_scene PUBLIC ${CMAKE_CURRENT_LIST_DIR})
target_link_libraries(canopy_path_scene PUBLIC canopy_test_support canopy_reference canopy::scene)
target_compile_options(canopy_path_scene PRIVATE ${CANOPY_WARNINGS})
canopy_add_test(NAME test_path_tracer SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_path_tracer.cpp LIBS canopy_path_scene canopy_reference)

# canopy_picture (ctest/bench/CMakeLists.txt): Canopy's and the baseline's picture against the path
# tracer, per class (docs/picture.md). picture_smoke runs it tiny and checks the form of its lines, under
# validation.
canopy_add_validated_test(NAME picture_smoke
  COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:canopy_picture> -DWORK_DIR=${CANOPY_TEST_OUTPUT_DIR}/@TEST@
          -P ${CMAKE_CURRENT_LIST_DIR}/bench/picture_smoke.cmake
  ENVIRONMENT ${CANOPY_TEST_ENV} CANOPY_VALIDATION=1 LABELS bench TIMEOUT 300)

# canopy_picture --peers: a peer's V in the baseline's shading (ctest/bench/picture_peers.h) against
# the Lambert values and the exact ray cast on one leaf over a ground.
if(TARGET canopy_peers_core)
  canopy_add_test(NAME test_picture_peers SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_picture_peers.cpp
    ${CMAKE_CURRENT_LIST_DIR}/bench/picture_peers.cpp LIBS canopy_peers_core canopy_sample_renderer canopy_test_support GPU)
  target_include_directories(test_picture_peers PRIVATE ${CMAKE_CURRENT_LIST_DIR}/bench)
endif()
