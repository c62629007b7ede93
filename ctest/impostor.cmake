# The far tier of level of detail (issue 24 item 2; docs/lod.md "The far tier"): impostors through the
# sample renderer, against the same trees drawn as leaves (test_impostor).
canopy_add_test(NAME test_impostor SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_impostor.cpp
  LIBS canopy_sample_renderer canopy_test_support canopy_renderer_figures GPU LABELS stability TIMEOUT 1200)
# (1200 s: 325 s plain on the loaded 2-core machine, under synchronization validation past 600 there; each renderer bakes its atlases.)

# canopy_forest_vista (ctest/bench; docs/lod.md "The vista"): vista_smoke runs it tiny under validation
# and checks the form of its lines only.
if(TARGET canopy_forest_vista)
  canopy_add_validated_test(NAME vista_smoke
    COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:canopy_forest_vista> -P ${CANOPY_BENCH_DIR}/vista_smoke.cmake
    ENVIRONMENT ${CANOPY_TEST_ENV} CANOPY_VALIDATION=1 LABELS bench TIMEOUT 300)
endif()
