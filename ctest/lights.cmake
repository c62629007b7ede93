# Spot and point lights (issue 15): their light maps against the CPU texel-ray reference
# (ctest/reference/local_light_rays.h), analytic cases and refusals.
canopy_add_test(NAME test_local_lights SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_local_lights.cpp
  ${CMAKE_CURRENT_LIST_DIR}/light_map_compare.cpp
  LIBS canopy_reference canopy_test_support GPU LABELS stability)

# Several lights in the sample renderer and the runner's --light (issue 15 item 2).
canopy_add_test(NAME test_scene_lights SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_scene_lights.cpp
  LIBS canopy_sample_renderer canopy_test_support GPU)
if(TARGET canopy_runner)
  target_compile_definitions(test_scene_lights PRIVATE CANOPY_RUNNER_PATH="$<TARGET_FILE:canopy_runner>")
  add_dependencies(test_scene_lights canopy_runner)
  if(TARGET canopy_aov_error)
    target_compile_definitions(test_scene_lights PRIVATE CANOPY_AOV_ERROR_PATH="$<TARGET_FILE:canopy_aov_error>")
    add_dependencies(test_scene_lights canopy_aov_error)
  endif()
endif()

# Every light-map encoding through the sample renderer (issue 16 item 4): V of a sun, spot and point
# light, the cascades and the filtered lookup against the exact ray cast, per encoding.
canopy_add_test(NAME test_light_map_encodings SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_light_map_encodings.cpp
  LIBS canopy_sample_renderer canopy_renderer_figures canopy_test_support canopy_reference GPU)
if(TARGET canopy_runner)
  target_compile_definitions(test_light_map_encodings PRIVATE CANOPY_RUNNER_PATH="$<TARGET_FILE:canopy_runner>")
  add_dependencies(test_light_map_encodings canopy_runner)
endif()
