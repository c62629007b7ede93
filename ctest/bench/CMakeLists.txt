# The measurement tools: executables that print figures (`kind key=value ...` lines and `name: value`
# headlines, docs/report-interface.md), not tests. `canopy report` runs them as child processes from
# CANOPY_TOOLS_OUTPUT_DIR, the one folder every tool is built into; their smoke tests and test_peers
# stay tests, registered in the area files of ctest/ (ctest/<area>.cmake), which run these targets.
# Added by ctest/CMakeLists.txt before the area files, so `if(TARGET ...)` there sees the tools.
# Libraries the area files define (canopy_path_scene, canopy_gltf_test_assets) are linked by name: CMake
# resolves them when it generates.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CANOPY_TOOLS_OUTPUT_DIR})
find_package(CLI11 CONFIG REQUIRED)

# canopy_bench_common: the Vulkan host, the default tree packed for the light pass, statistics, and the
# tools' one command line (bench_cli.h, over CLI11 as the runner's).
add_library(canopy_bench_common STATIC bench_common.cpp bench_cli.cpp)
target_include_directories(canopy_bench_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(canopy_bench_common PUBLIC canopy_test_support canopy_sample_host canopy::canopy glm::glm CLI11::CLI11)
target_compile_options(canopy_bench_common PRIVATE ${CANOPY_WARNINGS})

# canopy_tool(NAME <target> SOURCES <...> LIBS <...>): one measurement tool, with the project's warnings.
function(canopy_tool)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE canopy_bench_common ${ARG_LIBS})
  target_compile_options(${ARG_NAME} PRIVATE ${CANOPY_WARNINGS})
endfunction()

# The host-side raster passes (host_raster.h): the depth-only shadow pass Canopy's pass is measured
# against, and host replicas of Canopy's pass (canopy_bench_light, canopy_lights_figures).
add_library(canopy_bench_raster STATIC host_raster.cpp)
target_link_libraries(canopy_bench_raster PUBLIC canopy_bench_common)
target_compile_options(canopy_bench_raster PRIVATE ${CANOPY_WARNINGS})
canopy_embed_shaders(TARGET canopy_bench_raster
  SOURCES bench_raster.vert bench_position.vert bench_colour.frag bench_depth.frag
  INCLUDE_DIRS ${PROJECT_SOURCE_DIR}/glsl ${PROJECT_SOURCE_DIR}/include)

# canopy_renderer_figures: what the tools drawing through the sample renderer share (AOV planes, frame timing).
add_library(canopy_renderer_figures STATIC renderer_figures.cpp)
target_link_libraries(canopy_renderer_figures PUBLIC canopy_sample_renderer canopy_bench_common canopy_test_support canopy_reference)
target_compile_options(canopy_renderer_figures PRIVATE ${CANOPY_WARNINGS})

# Canopy's light pass against a depth-only shadow pass (docs/lighting.md).
canopy_tool(NAME canopy_bench_light SOURCES bench_light_pass.cpp LIBS canopy_bench_raster)
# Both self-shadow models against exact ray counts (docs/lighting.md).
canopy_tool(NAME canopy_lighting_error SOURCES lighting_error.cpp LIBS canopy_reference)
canopy_embed_shaders(TARGET canopy_lighting_error SOURCES lighting_error.comp
  INCLUDE_DIRS ${PROJECT_SOURCE_DIR}/glsl ${PROJECT_SOURCE_DIR}/include)
# Bake error against run time (docs/bake.md).
canopy_tool(NAME canopy_bake_error SOURCES bake_error.cpp)
# Whole-frame cost, Canopy (light pass + canopy shading) against a standard shadow map.
canopy_tool(NAME canopy_bench_frame SOURCES bench_frame.cpp LIBS canopy_renderer_figures)
# Light-pass time and memory against the instance count; crowns on one light ray (docs/forest.md).
canopy_tool(NAME canopy_bench_forest SOURCES bench_forest.cpp forest_view.cpp LIBS canopy_reference)
# The report's forest figures (V against the ray cast, bytes against the count, the frame against CSM).
canopy_tool(NAME canopy_forest_figures SOURCES forest_figures.cpp LIBS canopy_renderer_figures)
# The report's lights figures (V per light type, each type's pass against its depth map, 1..8 lights).
canopy_tool(NAME canopy_lights_figures SOURCES lights_figures.cpp LIBS canopy_renderer_figures canopy_bench_raster)
# Level of detail off and on: light-pass and frame time (the frame through the sample renderer), leaves
# drawn, V by distance (docs/lod.md).
canopy_tool(NAME canopy_bench_lod SOURCES bench_lod.cpp forest_view.cpp LIBS canopy_reference canopy_sample_renderer)
# The foliage's change per frame under a turning sun, and the acne on lit leaves (docs/lights.md).
canopy_tool(NAME canopy_light_flicker SOURCES light_flicker.cpp LIBS canopy_sample_renderer canopy_reference)
# The wind: light pass on / off, V posed and at rest, the re-bake's cost and error (docs/wind.md).
canopy_tool(NAME canopy_bench_wind SOURCES bench_wind.cpp LIBS canopy_reference canopy_sample_renderer)

if(CANOPY_WITH_GLTF)
  # V of an AOV file against the exact ray cast, per class (the report's forest figures).
  canopy_tool(NAME canopy_aov_error SOURCES aov_error.cpp LIBS canopy_test_support canopy_reference canopy::exr canopy::gltf)

  # canopy_peers (issue 16, 27; docs/peers.md): Canopy against the peer techniques on the same foliage,
  # light and map size. The passes, lookups, scenes and exact reference are a library shared with test_peers.
  add_library(canopy_peers_core STATIC peers/peer_scene.cpp peers/peer_gpu.cpp peers/peer_eval.cpp peers/peer_vk.cpp)
  target_include_directories(canopy_peers_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/peers)
  target_link_libraries(canopy_peers_core PUBLIC canopy_bench_common canopy_reference canopy::gltf)
  target_compile_options(canopy_peers_core PRIVATE ${CANOPY_WARNINGS})
  # The birch when CANOPY_ASSETS_DIR is not set (a measurement tool of this source tree).
  target_compile_definitions(canopy_peers_core PRIVATE "CANOPY_PEERS_ASSETS_DIR=\"${PROJECT_SOURCE_DIR}/ctest/data\"")
  canopy_embed_shaders(TARGET canopy_peers_core
    SOURCES bench_raster.vert bench_position.vert bench_depth.frag peers/peers_opacity_slices.frag
            peers/peers_deep_opacity.frag peers/peers_fourier.frag peers/peers_init.vert peers/peers_init.frag
            peers/peers_eval.comp peers/peers_moments.frag peers/peers_hashed.vert peers/peers_hashed.frag
    INCLUDE_DIRS ${PROJECT_SOURCE_DIR}/glsl ${PROJECT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR}/peers)
  canopy_tool(NAME canopy_peers SOURCES peers/peers_main.cpp LIBS canopy_peers_core)

  # The picture against a path tracer, per class, with FLIP (issue 23, docs/picture.md).
  # picture_peers.cpp: each peer's V (canopy_peers_core) in the baseline's shading (--peers).
  canopy_tool(NAME canopy_picture SOURCES picture_reference.cpp picture_peers.cpp
    LIBS canopy_sample_renderer canopy_path_scene canopy_reference canopy_peers_core canopy::exr canopy::gltf)
  target_compile_definitions(canopy_picture PRIVATE CANOPY_PICTURE_ASSETS_DIR="${PROJECT_SOURCE_DIR}/ctest/data"
    CANOPY_FLIP_PYTHON="${PROJECT_SOURCE_DIR}/ctest/flip/venv/bin/python" CANOPY_FLIP_SCRIPT="${PROJECT_SOURCE_DIR}/ctest/flip/picture_flip.py")
  # `canopy render`'s peak RSS on 2,500 and 100,000 glTF instances of one tree (docs/forest.md).
  canopy_tool(NAME canopy_forest_gltf_memory SOURCES forest_gltf_memory.cpp LIBS canopy_gltf_test_assets)
  target_include_directories(canopy_forest_gltf_memory PRIVATE ${PROJECT_SOURCE_DIR}/ctest)
  canopy_test_runs(canopy_forest_gltf_memory canopy_runner CANOPY_RUNNER_PATH)
endif()
# The foliage V error by distance ring on the embedded forest seen toward its edge (docs/forest.md).
canopy_tool(NAME canopy_forest_rings SOURCES forest_rings.cpp LIBS canopy_renderer_figures)
# The forest seen toward its edge: the frame's growth with 10x the trees, LOD and the far tier against
# neither (issue 24 item 4, docs/lod.md "The vista").
canopy_tool(NAME canopy_forest_vista SOURCES forest_vista.cpp LIBS canopy_renderer_figures)
