# The smoke tests of the measurement tools of ctest/bench/CMakeLists.txt (issue 4): bench_light_smoke
# runs canopy_bench_light (Canopy's light pass against a depth-only shadow pass) and
# canopy_lighting_error (both self-shadow models against exact ray counts) with a tiny configuration
# and checks only the form of their output (never a timing). Results are written down in docs/lighting.md.
add_test(NAME bench_light_smoke
  COMMAND ${CMAKE_COMMAND} -DBENCH=$<TARGET_FILE:canopy_bench_light> -DERROR_TOOL=$<TARGET_FILE:canopy_lighting_error>
          -P ${CANOPY_BENCH_DIR}/smoke.cmake)
set_tests_properties(bench_light_smoke PROPERTIES
  ENVIRONMENT "${CANOPY_TEST_ENV};CANOPY_VALIDATION=1"
  LABELS "gpu;bench"
  TIMEOUT 300
  SKIP_REGULAR_EXPRESSION "CANOPY_NO_DEVICE")

# canopy_peers (issue 16, 27; docs/peers.md): Canopy against the peer techniques on the same foliage,
# light and map size. It reads the birch and any glTF scene through canopy::gltf (CANOPY_WITH_GLTF).
if(TARGET canopy_peers)
  set(CANOPY_PEERS_DIR ${CANOPY_BENCH_DIR}/peers)
  # Every method's passes and lookup against its own formula on a stack of leaf layers.
  canopy_add_test(NAME test_peers SOURCES ${CANOPY_PEERS_DIR}/test_peers.cpp LIBS canopy_peers_core GPU LABELS bench)
  add_test(NAME peers_smoke
    COMMAND ${CMAKE_COMMAND} -DPEERS=$<TARGET_FILE:canopy_peers> -P ${CANOPY_PEERS_DIR}/peers_smoke.cmake)
  set_tests_properties(peers_smoke PROPERTIES
    ENVIRONMENT "${CANOPY_TEST_ENV};CANOPY_VALIDATION=1"
    LABELS "gpu;bench"
    TIMEOUT 300
    SKIP_REGULAR_EXPRESSION "CANOPY_NO_DEVICE")
endif()
