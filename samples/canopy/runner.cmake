# The `canopy` command-line runner: build/samples/canopy. Included by samples/CMakeLists.txt.
# Subcommands: render (cmd_render.cpp), bake (cmd_bake.cpp), and report (cmd_report.cpp) when the
# tests are built, because it runs the test suite's measurement tools.
find_package(CLI11 CONFIG REQUIRED)
# nlohmann-json (Debian nlohmann-json3-dev): the JSON files `canopy render` writes beside its images.
find_package(nlohmann_json CONFIG REQUIRED)
# libwebpmux (Debian libwebp-dev): WebPAnimEncoder for `canopy animate`'s animated preview.
find_package(PkgConfig REQUIRED)
pkg_check_modules(WEBPMUX REQUIRED IMPORTED_TARGET libwebpmux)

add_executable(canopy_runner
  ${CMAKE_CURRENT_LIST_DIR}/main.cpp
  ${CMAKE_CURRENT_LIST_DIR}/cmd_render.cpp
  ${CMAKE_CURRENT_LIST_DIR}/cmd_bake.cpp
  ${CMAKE_CURRENT_LIST_DIR}/forest_options.cpp
  ${CMAKE_CURRENT_LIST_DIR}/wind_options.cpp
  ${CMAKE_CURRENT_LIST_DIR}/light_options.cpp
  ${CMAKE_CURRENT_LIST_DIR}/cmd_animate.cpp
  ${CMAKE_CURRENT_LIST_DIR}/aov_output.cpp
  ${CMAKE_CURRENT_LIST_DIR}/webp_animation.cpp)
set_target_properties(canopy_runner PROPERTIES OUTPUT_NAME canopy RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/samples)
target_link_libraries(canopy_runner PRIVATE canopy_sample_renderer canopy::gltf canopy::exr canopy::files CLI11::CLI11 PkgConfig::WEBPMUX
  nlohmann_json::nlohmann_json)
target_compile_options(canopy_runner PRIVATE ${CANOPY_WARNINGS})

# `canopy report` (cmd_report.cpp, report_*.cpp) runs the test suite's measurement tools, so it is built
# with the tests. The tools are run from one folder: --tools-dir, else the build's tools folder, which
# ctest/report.cmake compiles in (CANOPY_REPORT_TOOLS_DIR); it defines canopy_report_tools too.
if(CANOPY_BUILD_TESTS)
  target_sources(canopy_runner PRIVATE ${CMAKE_CURRENT_LIST_DIR}/cmd_report.cpp ${CMAKE_CURRENT_LIST_DIR}/report_runs.cpp
                                       ${CMAKE_CURRENT_LIST_DIR}/report_sections.cpp ${CMAKE_CURRENT_LIST_DIR}/report_peers.cpp
                                       ${CMAKE_CURRENT_LIST_DIR}/report_forest.cpp ${CMAKE_CURRENT_LIST_DIR}/report_wind.cpp
                                       ${CMAKE_CURRENT_LIST_DIR}/report_lod.cpp ${CMAKE_CURRENT_LIST_DIR}/report_lights.cpp
                                       ${CMAKE_CURRENT_LIST_DIR}/report_picture.cpp)
  target_compile_definitions(canopy_runner PRIVATE CANOPY_HAS_REPORT_COMMAND)
endif()
