# The `canopy` command-line runner: build/samples/canopy. Included by samples/CMakeLists.txt.
find_package(CLI11 CONFIG REQUIRED)

add_executable(canopy_runner
  ${CMAKE_CURRENT_LIST_DIR}/main.cpp
  ${CMAKE_CURRENT_LIST_DIR}/cmd_render.cpp)
set_target_properties(canopy_runner PROPERTIES OUTPUT_NAME canopy RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/samples)
target_link_libraries(canopy_runner PRIVATE canopy_sample_renderer canopy::files CLI11::CLI11)
target_compile_options(canopy_runner PRIVATE ${CANOPY_WARNINGS})

# The bake subcommand lives in cmd_bake.cpp (another issue); build it in when it exists.
if(EXISTS ${CMAKE_CURRENT_LIST_DIR}/cmd_bake.cpp)
  target_sources(canopy_runner PRIVATE ${CMAKE_CURRENT_LIST_DIR}/cmd_bake.cpp)
  target_compile_definitions(canopy_runner PRIVATE CANOPY_HAS_BAKE_COMMAND)
endif()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_LIST_DIR})

# `canopy report` (cmd_report.cpp) runs the test suite's measurement tools; their paths are resolved at
# generate time (the tools are defined later, in ctest/). ctest/report.cmake adds the build dependency.
if(CANOPY_BUILD_TESTS AND EXISTS ${CMAKE_CURRENT_LIST_DIR}/cmd_report.cpp)
  target_sources(canopy_runner PRIVATE ${CMAKE_CURRENT_LIST_DIR}/cmd_report.cpp)
  target_compile_definitions(canopy_runner PRIVATE CANOPY_HAS_REPORT_COMMAND
    "CANOPY_REPORT_BAKE_ERROR=\"$<$<TARGET_EXISTS:canopy_bake_error>:$<TARGET_FILE:canopy_bake_error>>\""
    "CANOPY_REPORT_LIGHTING_ERROR=\"$<$<TARGET_EXISTS:canopy_lighting_error>:$<TARGET_FILE:canopy_lighting_error>>\""
    "CANOPY_REPORT_BENCH_LIGHT=\"$<$<TARGET_EXISTS:canopy_bench_light>:$<TARGET_FILE:canopy_bench_light>>\""
    "CANOPY_REPORT_BENCH_FRAME=\"$<$<TARGET_EXISTS:canopy_bench_frame>:$<TARGET_FILE:canopy_bench_frame>>\"")
endif()

# glTF input once canopy::gltf is implemented (its source is a placeholder until then).
if(TARGET canopy::gltf)
  file(READ ${PROJECT_SOURCE_DIR}/module/io/gltf_io.cpp canopy_gltf_source)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/module/io/gltf_io.cpp)
  if(canopy_gltf_source MATCHES "loadScene")
    target_link_libraries(canopy_runner PRIVATE canopy::gltf)
    target_compile_definitions(canopy_runner PRIVATE CANOPY_RUNNER_HAS_GLTF)
  endif()
endif()
