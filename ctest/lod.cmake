# Foliage level of detail (issue 17; docs/lod.md): the leaf order and the level choice on the CPU
# (test_lod), the light pass's count weight and leaf growth against the ray reference on the GPU
# (test_lod_light).
canopy_add_test(NAME test_lod SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_lod.cpp LABELS stability)
canopy_add_test(NAME test_lod_light
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_lod_light.cpp ${CMAKE_CURRENT_LIST_DIR}/light_map_compare.cpp
  LIBS canopy_reference canopy_test_support GPU LABELS stability)

# canopy_bench_lod (ctest/bench): light-pass and frame time (the frame through the sample renderer) and
# leaves drawn with LOD off and on at the default forest view, and (--errors) V against the exact ray cast
# of the full-detail forest by distance (docs/lod.md). lod_bench_smoke runs it tiny under validation and
# checks the form of its output and pictures only.
# Under synchronization validation too: the frames are the renderer's.
canopy_add_validated_test(NAME lod_bench_smoke
  COMMAND ${CMAKE_COMMAND} -DBENCH=$<TARGET_FILE:canopy_bench_lod> -DWORK_DIR=${CANOPY_TEST_OUTPUT_DIR}/@TEST@
          -P ${CANOPY_BENCH_DIR}/lod_smoke.cmake
  ENVIRONMENT ${CANOPY_TEST_ENV} CANOPY_VALIDATION=1 LABELS bench TIMEOUT 300)

# Level of detail through the sample renderer and `canopy render --lod on|off` (test_lod_render).
canopy_add_test(NAME test_lod_render SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_lod_render.cpp
  LIBS canopy_sample_renderer canopy_test_support GPU LABELS stability)
canopy_test_runs(test_lod_render canopy_runner CANOPY_RUNNER_PATH)
find_package(nlohmann_json CONFIG REQUIRED)  # json_text.h: the features JSON searched in its compact form
target_link_libraries(test_lod_render PRIVATE nlohmann_json::nlohmann_json)
