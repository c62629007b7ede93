# cmake -P driver for the consumer test: install -> configure -> build -> run.
include(${CMAKE_CURRENT_LIST_DIR}/../script_steps.cmake)
canopy_require_defined(run_consumer.cmake BUILD_DIR CONSUMER_SOURCE WORK_DIR GENERATOR)
set(prefix "${WORK_DIR}/prefix")
set(build "${WORK_DIR}/build")
file(REMOVE_RECURSE "${WORK_DIR}")

canopy_step("consumer test: install" ${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${prefix}")
set(compiler_arg)
if(CXX_COMPILER)
  set(compiler_arg "-DCMAKE_CXX_COMPILER=${CXX_COMPILER}")
endif()
canopy_step("consumer test: configure" ${CMAKE_COMMAND} -S "${CONSUMER_SOURCE}" -B "${build}" -G "${GENERATOR}"
     "-DCMAKE_PREFIX_PATH=${prefix}" ${compiler_arg} "-DCMAKE_CXX_FLAGS=${CXX_FLAGS}"
     "-DCMAKE_EXE_LINKER_FLAGS=${LINKER_FLAGS}")
canopy_step("consumer test: build" ${CMAKE_COMMAND} --build "${build}")
canopy_step("consumer test: run" "${build}/canopy_consumer")
message(STATUS "${step_output}")
if(NOT step_output MATCHES "consumer OK")
  message(FATAL_ERROR "consumer test: the consumer did not report OK")
endif()
