# CPU scene side: procedural tree, scene model helpers, glTF and EXR I/O (no GPU needed).
canopy_add_test(NAME test_scene SOURCES test_scene.cpp)
if(CANOPY_WITH_GLTF)
  find_package(nlohmann_json CONFIG REQUIRED)
  add_library(canopy_gltf_test_assets STATIC ${CMAKE_CURRENT_LIST_DIR}/gltf_test_assets.cpp)
  target_link_libraries(canopy_gltf_test_assets PUBLIC canopy::scene nlohmann_json::nlohmann_json)
  target_compile_options(canopy_gltf_test_assets PRIVATE ${CANOPY_WARNINGS})
  # The loader and writer by idea (shared helpers in gltf_test_helpers.h): loading, saving,
  # classification, fidelity.
  foreach(gltf_test IN ITEMS test_gltf test_gltf_save test_gltf_classify test_gltf_fidelity)
    canopy_add_test(NAME ${gltf_test} SOURCES ${gltf_test}.cpp LIBS canopy::gltf canopy_gltf_test_assets)
  endforeach()
  # What Canopy writes against the Khronos glTF-Validator and three.js's GLTFLoader (npm packages
  # pinned in ctest/gltf_tools/package.json, installed there by scripts/install-deps; skipped
  # without node). The `canopy bake` cases run the runner on lavapipe.
  canopy_add_test(NAME test_gltf_valid SOURCES test_gltf_valid.cpp LIBS canopy::gltf canopy_gltf_test_assets)
  set_tests_properties(test_gltf_valid PROPERTIES
    ENVIRONMENT "${CANOPY_TEST_ENV};CANOPY_TEST_OUTPUT_DIR=${CANOPY_TEST_OUTPUT_DIR}/test_gltf_valid;CANOPY_GLTF_TOOLS=${CMAKE_CURRENT_LIST_DIR}/gltf_tools"
    SKIP_REGULAR_EXPRESSION "CANOPY_NO_NODE;CANOPY_NO_DEVICE")
  if(TARGET canopy_runner)
    target_compile_definitions(test_gltf_valid PRIVATE CANOPY_RUNNER_EXE="$<TARGET_FILE:canopy_runner>")
    add_dependencies(test_gltf_valid canopy_runner)
  endif()
endif()
if(CANOPY_WITH_EXR)
  canopy_add_test(NAME test_exr SOURCES test_exr.cpp LIBS canopy::exr)
endif()
