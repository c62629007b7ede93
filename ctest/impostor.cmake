# The far tier of level of detail (issue 24 item 2; docs/lod.md "The far tier"): impostors through the
# sample renderer, against the same trees drawn as leaves (test_impostor).
canopy_add_test(NAME test_impostor SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_impostor.cpp
  LIBS canopy_sample_renderer canopy_test_support canopy_renderer_figures GPU LABELS stability)
