# find_package consumer test: installs this build into a temporary prefix, then configures, builds
# and runs ctest/consumer against it (find_package(Canopy CONFIG REQUIRED), canopy::canopy only).
# One driver script (cmake -P) does all four steps so a failure names the step.
add_test(NAME consumer_find_package
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${CMAKE_BINARY_DIR}
    -DCONSUMER_SOURCE=${CMAKE_CURRENT_LIST_DIR}/consumer
    -DWORK_DIR=${CMAKE_BINARY_DIR}/consumer-test
    -DGENERATOR=${CMAKE_GENERATOR}
    -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
    # The consumer links this build's static libcanopy.a: it needs the same instrumentation flags
    # (e.g. the sanitizer build of scripts/asan-tests).
    "-DCXX_FLAGS=${CMAKE_CXX_FLAGS}"
    "-DLINKER_FLAGS=${CMAKE_EXE_LINKER_FLAGS}"
    -P ${CMAKE_CURRENT_LIST_DIR}/consumer/run_consumer.cmake)
set_tests_properties(consumer_find_package PROPERTIES LABELS "install" TIMEOUT 300)
