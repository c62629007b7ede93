# `canopy report` (issue 5): the runner's report command runs the measurement tools below as child
# processes, so building the runner builds them. report_smoke runs `canopy report --quick` into the
# build tree and checks the FORM of what it writes (files, headline lines numeric), never a timing.
if(TARGET canopy_runner AND TARGET canopy_bake_error AND TARGET canopy_lighting_error AND TARGET canopy_bench_light
   AND TARGET canopy_bench_frame AND EXISTS ${PROJECT_SOURCE_DIR}/samples/canopy/cmd_report.cpp)
  add_dependencies(canopy_runner canopy_bake_error canopy_lighting_error canopy_bench_light canopy_bench_frame)
  find_program(CANOPY_GNUPLOT gnuplot)
  add_test(NAME report_smoke
    COMMAND ${CMAKE_COMMAND} -DRUNNER=$<TARGET_FILE:canopy_runner> -DOUT=${CANOPY_TEST_OUTPUT_DIR}/report_smoke
            -DGNUPLOT=${CANOPY_GNUPLOT} -P ${CMAKE_CURRENT_LIST_DIR}/report/report_smoke.cmake)
  set_tests_properties(report_smoke PROPERTIES ENVIRONMENT "${CANOPY_TEST_ENV}" LABELS "gpu;bench;report"
    TIMEOUT 400 SKIP_REGULAR_EXPRESSION "CANOPY_NO_DEVICE")
endif()
