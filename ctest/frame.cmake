# canopy_bench_frame: whole-frame cost, Canopy (light pass + canopy shading) versus a standard
# shadow map (depth pass + one tap). A measurement tool; the smoke test runs it tiny, under
# validation, and checks only the form of its output (never a timing).
if(TARGET canopy_sample_renderer)
  add_executable(canopy_bench_frame ${CMAKE_CURRENT_LIST_DIR}/bench/bench_frame.cpp)
  target_link_libraries(canopy_bench_frame PRIVATE canopy_sample_renderer canopy_bench_common canopy_renderer_figures)
  target_compile_options(canopy_bench_frame PRIVATE ${CANOPY_WARNINGS} -Wno-missing-field-initializers)
  add_test(NAME bench_frame_smoke
    COMMAND ${CMAKE_COMMAND} -DBENCH=$<TARGET_FILE:canopy_bench_frame> -P ${CMAKE_CURRENT_LIST_DIR}/bench/frame_smoke.cmake)
  set_tests_properties(bench_frame_smoke PROPERTIES ENVIRONMENT "${CANOPY_TEST_ENV};CANOPY_VALIDATION=1"
    LABELS "gpu;bench" TIMEOUT 300)
endif()
