# Forests through the sample renderer (issue 13, phase B): glTF instancing (node and
# EXT_mesh_gpu_instancing) as real instances, geometry bytes against the instance count, and the
# stability cases (zero/negative/huge scales, 10,000 instances at 1e4 m, a camera in a crown).
if(CANOPY_WITH_GLTF)
  canopy_add_test(NAME test_forest_render SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_forest_render.cpp
    LIBS canopy_sample_renderer canopy::gltf canopy_gltf_test_assets GPU LABELS stability)
  canopy_test_runs(test_forest_render canopy_runner CANOPY_RUNNER_PATH)  # the runner's --forest (render and bake)
  # glTF instancing never flattened (issue 24): memory of 100,000 against 2,500 instances through the
  # runner, 1 and 10^6 instances, 1e5 m out, every tree behind the camera, bad transforms by JSON path.
  canopy_add_test(NAME test_gltf_instancing SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_gltf_instancing.cpp
    LIBS canopy_sample_renderer canopy::gltf canopy_gltf_test_assets canopy_renderer_figures canopy_test_support canopy_reference GPU
    LABELS stability)
  canopy_test_runs(test_gltf_instancing canopy_runner CANOPY_RUNNER_PATH)
  # canopy_forest_gltf_memory (ctest/bench/CMakeLists.txt): `canopy render`'s peak RSS on 2,500 and 100,000 instances of one tree
  # (the report's forest_gltf_bytes_per_instance); test_gltf_instancing runs it under validation.
  canopy_test_runs(test_gltf_instancing canopy_forest_gltf_memory CANOPY_GLTF_MEMORY_TOOL)
endif()

# canopy_forest_figures (ctest/bench): the report's forest figures (V error against the ray cast,
# geometry bytes against the instance count, the frame against a cascaded shadow map);
# forest_figures_smoke runs it --quick under validation and checks the form of its lines.
add_test(NAME forest_figures_smoke
  COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:canopy_forest_figures> -P ${CMAKE_CURRENT_LIST_DIR}/bench/forest_figures_smoke.cmake)
set_tests_properties(forest_figures_smoke PROPERTIES ENVIRONMENT "${CANOPY_TEST_ENV};CANOPY_VALIDATION=1"
  LABELS "gpu;bench" TIMEOUT 300 SKIP_REGULAR_EXPRESSION "CANOPY_NO_DEVICE")
