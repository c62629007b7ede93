# The test suite. Each area adds its executables in its own ctest/<area>.cmake with
# canopy_add_test(); GPU tests (label `gpu`) run under validation with synchronization validation on
# too (label `sync`; canopy_add_validated_test below).
find_package(GTest CONFIG REQUIRED)

set(CANOPY_TEST_OUTPUT_DIR "${CMAKE_BINARY_DIR}/test-output" CACHE PATH "Where failing image tests write actual/diff images")
set(CANOPY_GOLDEN_DIR "${CMAKE_CURRENT_SOURCE_DIR}/golden")

add_library(canopy_test_host STATIC test_host.cpp)
target_include_directories(canopy_test_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(canopy_test_host PUBLIC canopy_sample_host canopy::canopy canopy::scene GTest::gtest)

# The independent CPU reference (ray casting written for the tests; no module code).
add_library(canopy_reference STATIC reference/ray_cast.cpp reference/instanced_scene.cpp reference/light_transmittance.cpp
  reference/local_light_rays.cpp reference/path_tracer.cpp)
target_include_directories(canopy_reference PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/reference)
find_package(Threads REQUIRED)
target_link_libraries(canopy_reference PUBLIC glm::glm Threads::Threads)

# Environment every Vulkan test runs under: lavapipe on one thread per test (ctest runs tests in
# parallel), its shader cache inside the build tree, goldens and outputs located.
set(CANOPY_TEST_ENV
  "LP_NUM_THREADS=1"
  "MESA_SHADER_CACHE_DIR=${CMAKE_BINARY_DIR}/mesa-shader-cache"
  "CANOPY_GOLDEN_DIR=${CANOPY_GOLDEN_DIR}"
  "CANOPY_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
  "CANOPY_ASSETS_DIR=${PROJECT_SOURCE_DIR}/ctest/data")

# Every Vulkan test runs under VK_LAYER_KHRONOS_validation with synchronization validation on top:
# the layer's core checks stay on when synchronization validation is enabled, so one run is clean
# under both (and costs one run, not two). -DCANOPY_TEST_SPLIT_SYNC=ON registers the former layout
# instead: a plain-validation run and a `.sync` twin, e.g. to tell which of the two reports a message.
option(CANOPY_TEST_SPLIT_SYNC "Run each Vulkan test twice: plain validation, and a .sync twin with synchronization validation" OFF)

# canopy_add_validated_test(NAME <name> COMMAND <...> [ENVIRONMENT <...>] [LABELS <...>] [TIMEOUT <s>]
#                           [SKIP <regex>] [SYNC_ENV <VAR=value>])
# A Vulkan test: registered once under core + synchronization validation (labels gpu, sync), or with
# CANOPY_TEST_SPLIT_SYNC as <name> and <name>.sync. `@TEST@` in COMMAND and ENVIRONMENT becomes the
# registered name (each variant writes under its own folder, so the twins can run in parallel).
# SYNC_ENV turns synchronization validation on (default CANOPY_SYNC_VALIDATION=1, read by test_host).
function(canopy_add_validated_test)
  cmake_parse_arguments(ARG "" "NAME;TIMEOUT;SKIP;SYNC_ENV" "COMMAND;ENVIRONMENT;LABELS" ${ARGN})
  if(NOT ARG_SYNC_ENV)
    set(ARG_SYNC_ENV "CANOPY_SYNC_VALIDATION=1")
  endif()
  if(NOT ARG_SKIP)
    set(ARG_SKIP "CANOPY_NO_DEVICE")
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  set(variants combined)
  if(CANOPY_TEST_SPLIT_SYNC)
    set(variants plain sync)
  endif()
  foreach(variant IN LISTS variants)
    set(test_name ${ARG_NAME})
    set(environment ${ARG_ENVIRONMENT})
    set(labels ${ARG_LABELS} gpu)
    if(variant STREQUAL "sync")
      set(test_name ${ARG_NAME}.sync)
    endif()
    if(NOT variant STREQUAL "plain")
      list(APPEND environment "${ARG_SYNC_ENV}")
      list(APPEND labels sync)
    endif()
    list(REMOVE_DUPLICATES labels)
    string(REPLACE "@TEST@" "${test_name}" command "${ARG_COMMAND}")
    string(REPLACE "@TEST@" "${test_name}" environment "${environment}")
    add_test(NAME ${test_name} COMMAND ${command})
    set_tests_properties(${test_name} PROPERTIES ENVIRONMENT "${environment}" LABELS "${labels}"
      TIMEOUT ${ARG_TIMEOUT} SKIP_REGULAR_EXPRESSION "${ARG_SKIP}")
  endforeach()
endfunction()

# canopy_add_test(NAME <name> SOURCES <...> [LIBS <...>] [GPU] [LABELS <...>] [TIMEOUT <s>])
# A GPU test goes through canopy_add_validated_test; a CPU test runs once, as it is.
function(canopy_add_test)
  cmake_parse_arguments(ARG "GPU" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE canopy_test_host GTest::gtest_main ${ARG_LIBS})
  target_compile_options(${ARG_NAME} PRIVATE ${CANOPY_WARNINGS})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  # All cases skipped because no Vulkan device exists -> ctest reports the test as skipped.
  set(environment ${CANOPY_TEST_ENV} "CANOPY_TEST_OUTPUT_DIR=${CANOPY_TEST_OUTPUT_DIR}/@TEST@")
  if(ARG_GPU)
    canopy_add_validated_test(NAME ${ARG_NAME} COMMAND ${ARG_NAME} --gtest_brief=1 ENVIRONMENT ${environment}
      LABELS ${ARG_LABELS} TIMEOUT ${ARG_TIMEOUT})
  else()
    string(REPLACE "@TEST@" "${ARG_NAME}" environment "${environment}")
    add_test(NAME ${ARG_NAME} COMMAND ${ARG_NAME} --gtest_brief=1)
    set_tests_properties(${ARG_NAME} PROPERTIES ENVIRONMENT "${environment}" LABELS "${ARG_LABELS}"
      TIMEOUT ${ARG_TIMEOUT} SKIP_REGULAR_EXPRESSION "CANOPY_NO_DEVICE")
  endif()
endfunction()

# A test that runs one of the project's executables: its path as the compile definition `definition`,
# built before the test. Nothing where that executable is not built.
function(canopy_test_runs test_target tool_target definition)
  if(TARGET ${tool_target})
    target_compile_definitions(${test_target} PRIVATE ${definition}="$<TARGET_FILE:${tool_target}>")
    add_dependencies(${test_target} ${tool_target})
  endif()
endfunction()

canopy_add_test(NAME test_context SOURCES test_context.cpp GPU)

# The measurement tools (ctest/bench/CMakeLists.txt) are built into one folder, the one `canopy report`
# runs them from (its --tools-dir default, compiled into the runner: docs/report-interface.md). The
# area files below register their smoke tests; CANOPY_BENCH_DIR is where those scripts live.
set(CANOPY_TOOLS_OUTPUT_DIR "${CMAKE_BINARY_DIR}/ctest" CACHE PATH "Where the measurement tools are built; canopy report's default --tools-dir")
set(CANOPY_BENCH_DIR ${CMAKE_CURRENT_SOURCE_DIR}/bench)
add_subdirectory(bench)

file(GLOB area_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(area IN LISTS area_files)
  include(${area})
endforeach()

# The CI-sized sanitizer share (`scripts/asan-tests --ci`, run by .ci/run): the EXR reader, hostile
# glTF/EXR/GeometryDesc input (its GPU cases go through createBake and createLightPass), the fuzz
# regressions (the glTF and EXR corpora too) and context creation, each with its sync twin,
# labelled `asan-ci` here once every area has added its tests. test_gltf and test_bake were left
# out: their sources alone were a sixth of the share's compile time, past its ~3 minutes on 2 cores.
foreach(test_name IN ITEMS test_exr test_atomic_file test_hostile_input test_fuzz_regressions test_context)
  foreach(variant IN ITEMS ${test_name} ${test_name}.sync)
    if(TEST ${variant})
      set_property(TEST ${variant} APPEND PROPERTY LABELS asan-ci)
    endif()
  endforeach()
endforeach()
