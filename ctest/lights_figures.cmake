# canopy_lights_figures: the report's lights figures (issue 15 item 4): V against the exact ray cast per
# light type on the default tree and the embedded forest, each light type's pass against a depth-only
# shadow map of the same type (spot, cube), the frame against 1, 2, 4, 8 lights. lights_figures_smoke
# runs it --quick under validation, checks the form of its lines and that the V errors are small.
# (The tool is built by ctest/bench/CMakeLists.txt.)
add_test(NAME lights_figures_smoke
  COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:canopy_lights_figures> -P ${CMAKE_CURRENT_LIST_DIR}/bench/lights_figures_smoke.cmake)
set_tests_properties(lights_figures_smoke PROPERTIES ENVIRONMENT "${CANOPY_TEST_ENV};CANOPY_VALIDATION=1"
  LABELS "gpu;bench" TIMEOUT 300 SKIP_REGULAR_EXPRESSION "CANOPY_NO_DEVICE")
