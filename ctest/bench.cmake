# Measurement tools (issue 4): canopy_bench_light (Canopy's light pass against a depth-only shadow
# pass) and canopy_lighting_error (both self-shadow models against exact ray counts). They are
# executables, not tests; bench_light_smoke runs both with a tiny configuration and checks only the
# form of their output (never a timing). Results are written down in docs/lighting.md.
set(CANOPY_BENCH_DIR ${CMAKE_CURRENT_LIST_DIR}/bench)

add_library(canopy_bench_common STATIC ${CANOPY_BENCH_DIR}/bench_common.cpp)
target_include_directories(canopy_bench_common PUBLIC ${CANOPY_BENCH_DIR})
target_link_libraries(canopy_bench_common PUBLIC canopy_test_support canopy_sample_host canopy::canopy glm::glm)

# The host-side raster passes (host_raster.h): the depth-only shadow pass Canopy's pass is measured
# against, and host replicas of Canopy's pass (canopy_bench_light, canopy_lights_figures).
add_library(canopy_bench_raster STATIC ${CANOPY_BENCH_DIR}/host_raster.cpp)
target_link_libraries(canopy_bench_raster PUBLIC canopy_bench_common)
target_compile_options(canopy_bench_raster PRIVATE ${CANOPY_WARNINGS} -Wno-missing-field-initializers)
canopy_embed_shaders(TARGET canopy_bench_raster
  SOURCES ${CANOPY_BENCH_DIR}/bench_raster.vert ${CANOPY_BENCH_DIR}/bench_position.vert
          ${CANOPY_BENCH_DIR}/bench_colour.frag ${CANOPY_BENCH_DIR}/bench_depth.frag
  INCLUDE_DIRS ${PROJECT_SOURCE_DIR}/glsl ${PROJECT_SOURCE_DIR}/include)

add_executable(canopy_bench_light ${CANOPY_BENCH_DIR}/bench_light_pass.cpp)
target_link_libraries(canopy_bench_light PRIVATE canopy_bench_raster)
target_compile_options(canopy_bench_light PRIVATE ${CANOPY_WARNINGS} -Wno-missing-field-initializers)

add_executable(canopy_lighting_error ${CANOPY_BENCH_DIR}/lighting_error.cpp)
target_link_libraries(canopy_lighting_error PRIVATE canopy_bench_common canopy_reference)
target_compile_options(canopy_lighting_error PRIVATE ${CANOPY_WARNINGS} -Wno-missing-field-initializers)
canopy_embed_shaders(TARGET canopy_lighting_error
  SOURCES ${CANOPY_BENCH_DIR}/lighting_error.comp
  INCLUDE_DIRS ${PROJECT_SOURCE_DIR}/glsl ${PROJECT_SOURCE_DIR}/include)

add_test(NAME bench_light_smoke
  COMMAND ${CMAKE_COMMAND} -DBENCH=$<TARGET_FILE:canopy_bench_light> -DERROR_TOOL=$<TARGET_FILE:canopy_lighting_error>
          -P ${CANOPY_BENCH_DIR}/smoke.cmake)
set_tests_properties(bench_light_smoke PROPERTIES
  ENVIRONMENT "${CANOPY_TEST_ENV};CANOPY_VALIDATION=1"
  LABELS "gpu;bench"
  TIMEOUT 300
  SKIP_REGULAR_EXPRESSION "CANOPY_NO_DEVICE")

# canopy_peers (issue 16): Canopy against the peer techniques (depth shadow map + PCF, opacity
# shadow maps, deep opacity maps, Fourier opacity maps; issue 27: moment shadow maps for translucent
# occluders, hashed shadow maps with and without temporal accumulation) on the same foliage, light and map size;
# light-pass and shading GPU time, light error against the exact ray cast, flicker under a turning
# light. Written here from the papers (docs/peers.md); `canopy report` tabulates it.
# It reads the birch and any glTF scene through canopy::gltf, so it is built with it (CANOPY_WITH_GLTF).
if(CANOPY_WITH_GLTF)
  set(CANOPY_PEERS_DIR ${CANOPY_BENCH_DIR}/peers)
  # The passes, lookups, scenes and exact reference, shared by the tool and its test.
  add_library(canopy_peers_core STATIC ${CANOPY_PEERS_DIR}/peer_scene.cpp ${CANOPY_PEERS_DIR}/peer_gpu.cpp
              ${CANOPY_PEERS_DIR}/peer_eval.cpp ${CANOPY_PEERS_DIR}/peer_vk.cpp)
  target_include_directories(canopy_peers_core PUBLIC ${CANOPY_PEERS_DIR})
  target_link_libraries(canopy_peers_core PUBLIC canopy_bench_common canopy_reference canopy::gltf)
  target_compile_options(canopy_peers_core PRIVATE ${CANOPY_WARNINGS} -Wno-missing-field-initializers)
  # The birch when CANOPY_ASSETS_DIR is not set (a measurement tool of this source tree).
  target_compile_definitions(canopy_peers_core PRIVATE "CANOPY_PEERS_ASSETS_DIR=\"${PROJECT_SOURCE_DIR}/ctest/data\"")
  canopy_embed_shaders(TARGET canopy_peers_core
    SOURCES ${CANOPY_BENCH_DIR}/bench_raster.vert ${CANOPY_BENCH_DIR}/bench_position.vert ${CANOPY_BENCH_DIR}/bench_depth.frag
            ${CANOPY_PEERS_DIR}/peers_opacity_slices.frag ${CANOPY_PEERS_DIR}/peers_deep_opacity.frag
            ${CANOPY_PEERS_DIR}/peers_fourier.frag ${CANOPY_PEERS_DIR}/peers_init.vert ${CANOPY_PEERS_DIR}/peers_init.frag
            ${CANOPY_PEERS_DIR}/peers_eval.comp ${CANOPY_PEERS_DIR}/peers_moments.frag ${CANOPY_PEERS_DIR}/peers_hashed.vert
            ${CANOPY_PEERS_DIR}/peers_hashed.frag
    INCLUDE_DIRS ${PROJECT_SOURCE_DIR}/glsl ${PROJECT_SOURCE_DIR}/include ${CANOPY_PEERS_DIR})
  add_executable(canopy_peers ${CANOPY_PEERS_DIR}/peers_main.cpp)
  target_link_libraries(canopy_peers PRIVATE canopy_peers_core)
  target_compile_options(canopy_peers PRIVATE ${CANOPY_WARNINGS} -Wno-missing-field-initializers)
  # Every method's passes and lookup against its own formula on a stack of leaf layers.
  canopy_add_test(NAME test_peers SOURCES ${CANOPY_PEERS_DIR}/test_peers.cpp LIBS canopy_peers_core GPU LABELS bench)
  add_test(NAME peers_smoke
    COMMAND ${CMAKE_COMMAND} -DPEERS=$<TARGET_FILE:canopy_peers> -P ${CANOPY_PEERS_DIR}/peers_smoke.cmake)
  set_tests_properties(peers_smoke PROPERTIES
    ENVIRONMENT "${CANOPY_TEST_ENV};CANOPY_VALIDATION=1"
    LABELS "gpu;bench"
    TIMEOUT 300
    SKIP_REGULAR_EXPRESSION "CANOPY_NO_DEVICE")
endif()
