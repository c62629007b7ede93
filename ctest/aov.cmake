# Per-pixel AOVs of the sample renderer (issue 13 item 5) against analytic scenes and the exact ray
# cast (ctest/aov_reference.h over ctest/reference/light_transmittance.h).
canopy_add_test(NAME test_aov SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_aov.cpp
  LIBS canopy_sample_renderer canopy_test_support canopy_reference GPU)
find_package(nlohmann_json CONFIG REQUIRED)  # the runner's AOV.json, parsed
target_link_libraries(test_aov PRIVATE canopy::exr nlohmann_json::nlohmann_json)
canopy_test_runs(test_aov canopy_runner CANOPY_RUNNER_PATH)

# canopy_aov_error (ctest/bench): V of an AOV file against the exact ray cast, per class.
if(TARGET canopy_aov_error)
  if(TARGET canopy_runner)
    add_test(NAME aov_error_smoke
      COMMAND ${CMAKE_COMMAND} -DRUNNER=$<TARGET_FILE:canopy_runner> -DTOOL=$<TARGET_FILE:canopy_aov_error>
              -DWORK_DIR=${CANOPY_TEST_OUTPUT_DIR} -P ${CMAKE_CURRENT_LIST_DIR}/bench/aov_smoke.cmake)
    set_tests_properties(aov_error_smoke PROPERTIES ENVIRONMENT "${CANOPY_TEST_ENV}" LABELS "gpu;bench" TIMEOUT 300
      SKIP_REGULAR_EXPRESSION "CANOPY_NO_DEVICE")
  endif()
endif()

# canopy_light_flicker (ctest/bench): the foliage transmittance's change per frame under a turning sun
# and the acne on lit leaves, from the renderer's AOVs against the exact ray cast (issue 15).
add_test(NAME light_flicker_smoke
  COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:canopy_light_flicker> -P ${CMAKE_CURRENT_LIST_DIR}/bench/flicker_smoke.cmake)
set_tests_properties(light_flicker_smoke PROPERTIES ENVIRONMENT "${CANOPY_TEST_ENV};CANOPY_VALIDATION=1" LABELS "gpu;bench"
  TIMEOUT 300 SKIP_REGULAR_EXPRESSION "CANOPY_NO_DEVICE")
