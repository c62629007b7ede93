# `canopy report`: the runner's report command runs the measurement tools (ctest/bench) as child
# processes from one folder, CANOPY_TOOLS_OUTPUT_DIR, compiled into the runner as its --tools-dir default
# (docs/report-interface.md). canopy_report_tools builds them all (the full build does too; building the
# runner alone does not). report_smoke runs `canopy report --quick` into the
# build tree and checks the FORM of what it writes (files, headline lines), never a timing.
if(TARGET canopy_runner)  # absent with -DCANOPY_BUILD_SAMPLES=OFF
  target_compile_definitions(canopy_runner PRIVATE CANOPY_REPORT_TOOLS_DIR="${CANOPY_TOOLS_OUTPUT_DIR}")
  add_custom_target(canopy_report_tools)
  add_dependencies(canopy_report_tools canopy_runner canopy_bake_error canopy_lighting_error canopy_bench_light
                   canopy_bench_frame canopy_forest_figures canopy_bench_forest canopy_bench_wind canopy_bench_lod
                   canopy_lights_figures canopy_light_flicker canopy_forest_rings canopy_forest_vista canopy_picture)
  if(TARGET canopy_forest_gltf_memory)
    add_dependencies(canopy_report_tools canopy_forest_gltf_memory)
  endif()
  if(CANOPY_WITH_GLTF)  # canopy_peers reads glTF scenes; without it the report names it as missing
    add_dependencies(canopy_report_tools canopy_peers)
  endif()
  find_program(CANOPY_GNUPLOT gnuplot)
  add_test(NAME report_smoke
    COMMAND ${CMAKE_COMMAND} -DRUNNER=$<TARGET_FILE:canopy_runner> -DOUT=${CANOPY_TEST_OUTPUT_DIR}/report_smoke
            -DTOOLS_DIR=${CANOPY_TOOLS_OUTPUT_DIR}
            -DGNUPLOT=${CANOPY_GNUPLOT} -P ${CMAKE_CURRENT_LIST_DIR}/report/report_smoke.cmake)
  set_tests_properties(report_smoke PROPERTIES ENVIRONMENT "${CANOPY_TEST_ENV}" LABELS "gpu;bench;report"
    TIMEOUT 900 SKIP_REGULAR_EXPRESSION "CANOPY_NO_DEVICE")  # 900: 228 s at load 15 with the main pass pre-specialised (it timed out at 500 s there before)
endif()

# The report's paired headlines (median, min-max, NOISE) read back from the tools' lines, and the one
# device choice of every host (CANOPY_VK_DEVICE): analytic cases, no measurement.
if(TARGET canopy_runner)
  canopy_add_test(NAME test_report_paired GPU
    SOURCES test_report_paired.cpp ${PROJECT_SOURCE_DIR}/samples/canopy/report_runs.cpp
            ${PROJECT_SOURCE_DIR}/samples/canopy/report_sections.cpp
    LIBS canopy_bench_common)
  target_include_directories(test_report_paired PRIVATE ${PROJECT_SOURCE_DIR}/samples/canopy)
endif()
