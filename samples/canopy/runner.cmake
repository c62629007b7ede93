# The `canopy` command-line runner: build/samples/canopy. Included by samples/CMakeLists.txt.
# Subcommands: render (cmd_render.cpp), bake (cmd_bake.cpp), and report (cmd_report.cpp) when the
# tests are built, because it runs the test suite's measurement tools.
find_package(CLI11 CONFIG REQUIRED)

add_executable(canopy_runner
  ${CMAKE_CURRENT_LIST_DIR}/main.cpp
  ${CMAKE_CURRENT_LIST_DIR}/cmd_render.cpp
  ${CMAKE_CURRENT_LIST_DIR}/cmd_bake.cpp)
set_target_properties(canopy_runner PROPERTIES OUTPUT_NAME canopy RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/samples)
target_link_libraries(canopy_runner PRIVATE canopy_sample_renderer canopy::gltf canopy::files CLI11::CLI11)
target_compile_options(canopy_runner PRIVATE ${CANOPY_WARNINGS})

# `canopy report` (cmd_report.cpp) runs the test suite's measurement tools; their paths are resolved at
# generate time (the tools are defined later, in ctest/). ctest/report.cmake adds the build dependency.
if(CANOPY_BUILD_TESTS)
  target_sources(canopy_runner PRIVATE ${CMAKE_CURRENT_LIST_DIR}/cmd_report.cpp)
  target_compile_definitions(canopy_runner PRIVATE CANOPY_HAS_REPORT_COMMAND
    "CANOPY_REPORT_BAKE_ERROR=\"$<$<TARGET_EXISTS:canopy_bake_error>:$<TARGET_FILE:canopy_bake_error>>\""
    "CANOPY_REPORT_LIGHTING_ERROR=\"$<$<TARGET_EXISTS:canopy_lighting_error>:$<TARGET_FILE:canopy_lighting_error>>\""
    "CANOPY_REPORT_BENCH_LIGHT=\"$<$<TARGET_EXISTS:canopy_bench_light>:$<TARGET_FILE:canopy_bench_light>>\""
    "CANOPY_REPORT_BENCH_FRAME=\"$<$<TARGET_EXISTS:canopy_bench_frame>:$<TARGET_FILE:canopy_bench_frame>>\"")
endif()
