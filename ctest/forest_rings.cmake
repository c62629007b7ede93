# canopy_forest_rings (ctest/bench/CMakeLists.txt; issue 24 item 3): the foliage V error by distance ring on the embedded forest seen
# toward its edge, LOD off and on, against the lone tree; forest_rings_smoke runs it tiny under validation,
# checks the form of its lines and that bad options are refused by name.
add_test(NAME forest_rings_smoke
  COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:canopy_forest_rings> -P ${CMAKE_CURRENT_LIST_DIR}/bench/forest_rings_smoke.cmake)
set_tests_properties(forest_rings_smoke PROPERTIES ENVIRONMENT "${CANOPY_TEST_ENV};CANOPY_VALIDATION=1"
  LABELS "gpu;bench" TIMEOUT 300 SKIP_REGULAR_EXPRESSION "CANOPY_NO_DEVICE")
