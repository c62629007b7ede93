# Issue 7 (docs/features.md): what a scene leaves out, and the core library alone.
canopy_add_test(NAME test_features SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_features.cpp
  LIBS canopy_sample_renderer canopy_test_support GPU)
find_package(nlohmann_json CONFIG REQUIRED)  # json_text.h: the features JSON searched in its compact form
target_link_libraries(test_features PRIVATE nlohmann_json::nlohmann_json)

# The core library configures, builds and links with neither tinygltf nor OpenEXR: a fresh
# configure in a temporary build directory with both off, samples and tests off, building only
# the `canopy` target, then a check that the archive needs no tinygltf / OpenEXR symbol.
add_test(NAME core_build_without_gltf_exr
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_BINARY_DIR}/core-only-build
    -DGENERATOR=${CMAKE_GENERATOR}
    -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
    -P ${CMAKE_CURRENT_LIST_DIR}/features/build_core.cmake)
set_tests_properties(core_build_without_gltf_exr PROPERTIES LABELS "build" TIMEOUT 600)

# `canopy render --features-json` end to end (the runner writes the file, nlohmann parses it).
find_package(nlohmann_json CONFIG QUIET)
if(TARGET canopy_runner AND TARGET nlohmann_json::nlohmann_json)
  target_compile_definitions(test_features PRIVATE CANOPY_RUNNER_PATH="$<TARGET_FILE:canopy_runner>"
    CANOPY_FEATURES_TEST_OUTPUT="${CMAKE_BINARY_DIR}/test-output/features")
  target_link_libraries(test_features PRIVATE nlohmann_json::nlohmann_json)
  add_dependencies(test_features canopy_runner)
endif()
