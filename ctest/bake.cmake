# The bake (paper sect. 3.1): ID cube raster + count pass against the CPU ray caster and analytic
# counts (GPU), and Eq. 3 against hand-computed values (CPU).
canopy_add_test(NAME test_bake SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_bake.cpp LIBS canopy_reference canopy_test_support GPU)
canopy_add_test(NAME test_ambient SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_ambient.cpp)
canopy_add_test(NAME test_leaf_bounce SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_leaf_bounce.cpp LIBS canopy::scene)
canopy_add_test(NAME test_leaf_neighbours SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_leaf_neighbours.cpp LIBS canopy::scene)

# `canopy bake` end to end: runs the built runner on glTF files the test writes and on the birch,
# reloads the output with canopy::gltf and checks it against the CSV and analytic areas, and against
# the render-time bake and the renderer (one bake driver, one ambient).
canopy_add_test(NAME test_bake_cli SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_bake_cli.cpp LIBS canopy::gltf canopy_sample_renderer GPU)
canopy_test_runs(test_bake_cli canopy_runner CANOPY_RUNNER_EXE)

# canopy_bake_error (ctest/bench): bake error against run time; bake_smoke runs it tiny under
# validation and checks the form of its output lines only.
add_test(NAME bake_smoke COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:canopy_bake_error>
         -P ${CMAKE_CURRENT_LIST_DIR}/bench/bake_smoke.cmake)
set_tests_properties(bake_smoke PROPERTIES ENVIRONMENT "${CANOPY_TEST_ENV};CANOPY_VALIDATION=1" LABELS "gpu;bench"
                     TIMEOUT 300 SKIP_REGULAR_EXPRESSION "CANOPY_NO_DEVICE")
