# The physical leaf and the light the crown scatters (docs/lighting.md, "The leaf", "The light the
# leaves scatter"): the scene renderer's shading against analytic answers (a single leaf, a slab of
# leaves against the one-dimensional adding solution, the ground under n leaves).
# TIMEOUT: under validation on the shared 2-core machine (load 14) its 10 cases took 872 s, past the default 600.
canopy_add_test(NAME test_leaf SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_leaf.cpp
  LIBS canopy_sample_renderer canopy_test_support
  GPU TIMEOUT 1200)
