# The scene renderer and the `canopy` runner: image diffs against ctest/golden/, analytic pixel
# checks, and runs of the built binary on good and bad input.
canopy_add_test(NAME test_render
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_render.cpp ${CMAKE_CURRENT_LIST_DIR}/image_diff.cpp
  LIBS canopy_sample_renderer canopy_test_support
  GPU)
canopy_test_runs(test_render canopy_runner CANOPY_RUNNER_PATH)
find_package(nlohmann_json CONFIG REQUIRED)  # the runner's light-map JSON, parsed
target_link_libraries(test_render PRIVATE nlohmann_json::nlohmann_json)

# docs/integration.md's walkthrough is the host-integration example's code (regions marked in its
# sources): fails when a block of the doc differs from the region it shows.
add_test(NAME integration_walkthrough COMMAND ${CMAKE_COMMAND}
  -DSAMPLE=${PROJECT_SOURCE_DIR}/samples/host_integration/main.cpp,${PROJECT_SOURCE_DIR}/samples/host_integration/shaders/host_leaves.frag
  -DDOC=${PROJECT_SOURCE_DIR}/docs/integration.md -P ${PROJECT_SOURCE_DIR}/samples/host_integration/check_walkthrough.cmake)

# The host-integration example as a test: its own volk host, Canopy recorded into its command
# buffers; fails on any validation error (synchronization validation included).
if(TARGET canopy_host_integration)
  canopy_add_validated_test(NAME host_integration COMMAND canopy_host_integration ENVIRONMENT ${CANOPY_TEST_ENV}
    SYNC_ENV VK_LAYER_ENABLES=VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT TIMEOUT 300
    SKIP "no Vulkan 1.3 device;no Vulkan loader")
  # Its two light maps (sun, spot) texel by texel against the ray cast of its four trees.
  canopy_add_test(NAME test_host_integration SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_host_integration.cpp
    ${CMAKE_CURRENT_LIST_DIR}/light_map_compare.cpp
    LIBS canopy_test_support canopy_reference canopy::scene
    GPU)
  target_include_directories(test_host_integration PRIVATE ${PROJECT_SOURCE_DIR}/samples/host_integration)
  canopy_test_runs(test_host_integration canopy_host_integration CANOPY_HOST_INTEGRATION_PATH)
endif()

# glTF's COLOR_0 in the renderer: every class tinted, alpha cuts, the bake's display COLOR_0 tints
# nothing (a file `canopy bake` wrote); analytic Lambert values.
if(CANOPY_WITH_GLTF)
  canopy_add_test(NAME test_vertex_colors SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_vertex_colors.cpp
    LIBS canopy_sample_renderer canopy::gltf canopy_gltf_test_assets canopy_test_support
    GPU)
  canopy_test_runs(test_vertex_colors canopy_runner CANOPY_RUNNER_PATH)
endif()
