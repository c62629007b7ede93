# canopy_bench_frame: whole-frame cost, Canopy (light pass + canopy shading) versus a standard
# shadow map (depth pass + one tap). A measurement tool; the smoke test runs it tiny, under
# validation, and checks only the form of its output (never a timing).
# (The tool is built by ctest/bench/CMakeLists.txt.)
if(TARGET canopy_bench_frame)
  add_test(NAME bench_frame_smoke
    COMMAND ${CMAKE_COMMAND} -DBENCH=$<TARGET_FILE:canopy_bench_frame> -P ${CMAKE_CURRENT_LIST_DIR}/bench/frame_smoke.cmake)
  set_tests_properties(bench_frame_smoke PROPERTIES ENVIRONMENT "${CANOPY_TEST_ENV};CANOPY_VALIDATION=1"
    LABELS "gpu;bench" TIMEOUT 300)
endif()
