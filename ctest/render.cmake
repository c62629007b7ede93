# The scene renderer and the `canopy` runner: image diffs against ctest/golden/, analytic pixel
# checks, and runs of the built binary on good and bad input.
canopy_add_test(NAME test_render
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_render.cpp ${CMAKE_CURRENT_LIST_DIR}/image_diff.cpp
  LIBS canopy_sample_renderer canopy_test_support
  GPU)
canopy_test_runs(test_render canopy_runner CANOPY_RUNNER_PATH)

# The host-integration example as a test: its own volk host, Canopy recorded into its command
# buffers; fails on any validation error. Also under synchronization validation.
if(TARGET canopy_host_integration)
  add_test(NAME host_integration COMMAND canopy_host_integration)
  add_test(NAME host_integration.sync COMMAND canopy_host_integration)
  set_tests_properties(host_integration PROPERTIES ENVIRONMENT "${CANOPY_TEST_ENV}" LABELS "gpu" TIMEOUT 300
    SKIP_REGULAR_EXPRESSION "no Vulkan 1.3 device;no Vulkan loader")
  set_tests_properties(host_integration.sync PROPERTIES
    ENVIRONMENT "${CANOPY_TEST_ENV};VK_LAYER_ENABLES=VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT"
    LABELS "gpu;sync" TIMEOUT 300 SKIP_REGULAR_EXPRESSION "no Vulkan 1.3 device;no Vulkan loader")
endif()
