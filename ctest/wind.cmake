# Wind (issue 14): glsl/canopy_wind.glsl on the GPU against its CPU twin (a test-only compute shader,
# glsl/wind_eval.comp), posed light maps against the reference ray caster on the CPU-posed geometry,
# the wind weights, and the stability cases (strength 0, huge strength, t = 1e7 s).
canopy_add_test(NAME test_wind SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_wind.cpp ${CMAKE_CURRENT_LIST_DIR}/light_map_compare.cpp
  LIBS canopy_reference canopy_test_support canopy::gltf GPU LABELS stability)
canopy_embed_shaders(TARGET test_wind
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/glsl/wind_eval.comp
  INCLUDE_DIRS ${PROJECT_SOURCE_DIR}/glsl ${PROJECT_SOURCE_DIR}/include)

# canopy_bench_wind: the light pass with the wind on / off, V against the exact ray cast at posed
# frames and at rest, the rest-pose bake's error over an animation and the per-frame re-bake's cost
# and error (the report's wind section). wind_bench_smoke runs it tiny under validation and checks
# the FORM of its lines only.
# (The tool is built by ctest/bench/CMakeLists.txt.)
if(TARGET canopy_bench_wind)
  add_test(NAME wind_bench_smoke
    COMMAND ${CMAKE_COMMAND} -DBENCH=$<TARGET_FILE:canopy_bench_wind> -P ${CANOPY_BENCH_DIR}/wind_smoke.cmake)
  set_tests_properties(wind_bench_smoke PROPERTIES
    ENVIRONMENT "${CANOPY_TEST_ENV};CANOPY_VALIDATION=1"
    LABELS "gpu;bench"
    TIMEOUT 300
    SKIP_REGULAR_EXPRESSION "CANOPY_NO_DEVICE")
endif()

# The runner's wind options and `canopy animate` through the executable (libwebpdemux decodes the preview);
# test_animate_cli: animate's sun, camera, temporal V, light lookup and AOV options.
if(TARGET canopy_runner)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(WEBPDEMUX REQUIRED IMPORTED_TARGET libwebpdemux)
  canopy_add_test(NAME test_wind_cli SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_wind_cli.cpp
    LIBS canopy::gltf canopy_sample_image PkgConfig::WEBPDEMUX)
  canopy_test_runs(test_wind_cli canopy_runner CANOPY_RUNNER_PATH)
  canopy_add_test(NAME test_animate_cli SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_animate_cli.cpp LIBS canopy::exr GPU)
  canopy_test_runs(test_animate_cli canopy_runner CANOPY_RUNNER_PATH)
endif()
