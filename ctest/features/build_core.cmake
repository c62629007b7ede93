# cmake -P driver of the `core_build_without_gltf_exr` test (ctest/features.cmake): configure the
# source tree with -DCANOPY_WITH_GLTF=OFF -DCANOPY_WITH_EXR=OFF (samples and tests off), build only
# the `canopy` target, and check the library references no tinygltf / OpenEXR symbol.
include(${CMAKE_CURRENT_LIST_DIR}/../script_steps.cmake)
canopy_require_defined(build_core.cmake SOURCE_DIR WORK_DIR GENERATOR CXX_COMPILER)

file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")

canopy_step("configure step" ${CMAKE_COMMAND} -S "${SOURCE_DIR}" -B "${WORK_DIR}" -G "${GENERATOR}"
    -DCMAKE_CXX_COMPILER=${CXX_COMPILER} -DCMAKE_BUILD_TYPE=Release
    -DCANOPY_WITH_GLTF=OFF -DCANOPY_WITH_EXR=OFF -DCANOPY_BUILD_SAMPLES=OFF -DCANOPY_BUILD_TESTS=OFF)
# The configure itself must not have looked for the optional packages.
file(READ "${WORK_DIR}/CMakeCache.txt" cache)
if(cache MATCHES "TinyGLTF_DIR:PATH=/" OR cache MATCHES "OpenEXR_DIR:PATH=/")
  message(FATAL_ERROR "configure step: TinyGLTF or OpenEXR was searched for with both options OFF")
endif()

canopy_step("build step (target canopy)" ${CMAKE_COMMAND} --build "${WORK_DIR}" --target canopy)

file(GLOB_RECURSE libs "${WORK_DIR}/*libcanopy.a" "${WORK_DIR}/*libcanopy.so")
list(LENGTH libs n)
if(n EQUAL 0)
  message(FATAL_ERROR "link step: no libcanopy.a / libcanopy.so under ${WORK_DIR}")
endif()
find_program(NM nm)
if(NM)
  list(GET libs 0 lib)
  execute_process(COMMAND ${NM} -C -u "${lib}" RESULT_VARIABLE rc OUTPUT_VARIABLE symbols ERROR_QUIET)
  if(symbols MATCHES "tinygltf::" OR symbols MATCHES "Imf_[0-9_]*::")
    message(FATAL_ERROR "link step: ${lib} references tinygltf or OpenEXR symbols")
  endif()
endif()
message(STATUS "core library built without tinygltf and OpenEXR: ${libs}")
