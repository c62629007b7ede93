# Per-asset self-shadow maps (issue 24 item 3; docs/forest.md "Self-shadow maps"): every layer against
# the ray caster of the asset alone (RGBA and stencil encodings), drawn once under a fixed sun, memory
# and refusals by name; through the sample renderer one rotated instance near and 1e5 m from the
# origin, and a forest under a sun and a spot, against the exact ray cast.
canopy_add_test(NAME test_self_shadow
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_self_shadow.cpp ${CMAKE_CURRENT_LIST_DIR}/light_map_compare.cpp
  LIBS canopy_sample_renderer canopy_reference canopy_test_support canopy_renderer_figures GPU LABELS stability
  TIMEOUT 1200)
