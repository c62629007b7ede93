# canopy_lights_figures: the report's lights figures (issue 15 item 4): V against the exact ray cast per
# light type on the default tree and the embedded forest, each light type's pass against a depth-only
# shadow map of the same type (spot, cube), the frame against 1, 2, 4, 8 lights. lights_figures_smoke
# runs it --quick under validation, checks the form of its lines and that the V errors are small.
# canopy_renderer_figures: what it shares with canopy_forest_figures (AOV planes, frame timing).
add_library(canopy_renderer_figures STATIC ${CMAKE_CURRENT_LIST_DIR}/bench/renderer_figures.cpp)
target_link_libraries(canopy_renderer_figures PUBLIC canopy_sample_renderer canopy_bench_common canopy_test_support canopy_reference)
target_compile_options(canopy_renderer_figures PRIVATE ${CANOPY_WARNINGS})

add_executable(canopy_lights_figures ${CMAKE_CURRENT_LIST_DIR}/bench/lights_figures.cpp)
target_link_libraries(canopy_lights_figures PRIVATE canopy_renderer_figures canopy_bench_raster)
target_compile_options(canopy_lights_figures PRIVATE ${CANOPY_WARNINGS})
add_test(NAME lights_figures_smoke
  COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:canopy_lights_figures> -P ${CMAKE_CURRENT_LIST_DIR}/bench/lights_figures_smoke.cmake)
set_tests_properties(lights_figures_smoke PROPERTIES ENVIRONMENT "${CANOPY_TEST_ENV};CANOPY_VALIDATION=1"
  LABELS "gpu;bench" TIMEOUT 300 SKIP_REGULAR_EXPRESSION "CANOPY_NO_DEVICE")
