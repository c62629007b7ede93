# Issue 6, stability: hostile input (CPU and GPU), fuzz regression replay, allocation-failure
# injection. All carry the label `stability`; each process has a short timeout so a hang fails fast.
if(CANOPY_WITH_GLTF AND CANOPY_WITH_EXR)
  find_package(nlohmann_json CONFIG REQUIRED)
  canopy_add_test(NAME test_hostile_input SOURCES test_hostile_input.cpp GPU
    LIBS canopy::gltf canopy::exr canopy_gltf_test_assets LABELS stability TIMEOUT 120)

  canopy_add_test(NAME test_fuzz_regressions
    SOURCES fuzz/test_fuzz_regressions.cpp fuzz/fuzz_entry_gltf.cpp fuzz/fuzz_entry_exr.cpp
    LIBS canopy::gltf canopy::exr LABELS stability TIMEOUT 120)
  target_compile_definitions(test_fuzz_regressions PRIVATE CANOPY_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fuzz")
  target_include_directories(test_fuzz_regressions PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/fuzz)
endif()

# The readers under a low address-space limit (forked children): refusals by size, not bad_alloc.
if(CANOPY_WITH_EXR AND TARGET canopy_sample_image)
  canopy_add_test(NAME test_reader_limits SOURCES test_reader_limits.cpp LIBS canopy::exr canopy_sample_image LABELS stability TIMEOUT 120)
endif()

canopy_add_test(NAME test_allocation_failure SOURCES test_allocation_failure.cpp GPU LABELS stability TIMEOUT 300)
