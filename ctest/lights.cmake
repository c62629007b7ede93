# Spot and point lights (issue 15): their light maps against the CPU texel-ray reference
# (ctest/reference/local_light_rays.h), analytic cases and refusals.
canopy_add_test(NAME test_local_lights SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_local_lights.cpp
  ${CMAKE_CURRENT_LIST_DIR}/light_map_compare.cpp
  LIBS canopy_reference canopy_test_support GPU LABELS stability)

# Several lights in the sample renderer and the runner's --light (issue 15 item 2).
canopy_add_test(NAME test_scene_lights SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_scene_lights.cpp
  LIBS canopy_sample_renderer canopy_test_support GPU)
canopy_test_runs(test_scene_lights canopy_runner CANOPY_RUNNER_PATH)
find_package(nlohmann_json CONFIG REQUIRED)  # the runner's AOV.json, parsed
target_link_libraries(test_scene_lights PRIVATE nlohmann_json::nlohmann_json)
canopy_test_runs(test_scene_lights canopy_aov_error CANOPY_AOV_ERROR_PATH)  # read only inside the runner's tests

# Every light-map encoding through the sample renderer (issue 16 item 4): V of a sun, spot and point
# light, the cascades and the filtered lookup against the exact ray cast, per encoding.
canopy_add_test(NAME test_light_map_encodings SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_light_map_encodings.cpp
  LIBS canopy_sample_renderer canopy_renderer_figures canopy_test_support canopy_reference GPU)
canopy_test_runs(test_light_map_encodings canopy_runner CANOPY_RUNNER_PATH)
target_link_libraries(test_light_map_encodings PRIVATE nlohmann_json::nlohmann_json)  # json_text.h

# Temporal V in the sample renderer (issue 15 item 3): a turning sun's flicker of V against the exact
# ray cast's, with and without RenderSettings::temporalV, and the history rejected after a camera jump.
canopy_add_test(NAME test_temporal_v SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_temporal_v.cpp
  LIBS canopy_sample_renderer canopy_test_support canopy_reference GPU)
# glsl/canopy_temporal.glsl, the include a host calls for temporal V, on the GPU against analytic
# cases and a CPU twin (a test-only compute shader, glsl/temporal_eval.comp).
canopy_add_test(NAME test_temporal_include SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_temporal_include.cpp
  LIBS canopy_test_support GPU)
canopy_embed_shaders(TARGET test_temporal_include
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/glsl/temporal_eval.comp
  INCLUDE_DIRS ${PROJECT_SOURCE_DIR}/glsl ${PROJECT_SOURCE_DIR}/include)
