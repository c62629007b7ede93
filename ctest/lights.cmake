# Spot and point lights (issue 15): their light maps against the CPU texel-ray reference
# (ctest/reference/local_light_rays.h), analytic cases and refusals.
canopy_add_test(NAME test_local_lights SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_local_lights.cpp
  ${CMAKE_CURRENT_LIST_DIR}/light_map_compare.cpp
  LIBS canopy_reference canopy_test_support GPU LABELS stability)
