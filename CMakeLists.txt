cmake_minimum_required(VERSION 3.25)
project(Canopy VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

option(CANOPY_WITH_GLTF "Build canopy::gltf (tinygltf import/export)" ON)
option(CANOPY_WITH_EXR "Build canopy::exr (OpenEXR I/O)" ON)
option(CANOPY_BUILD_SAMPLES "Build the canopy runner and the host-integration example" ON)
option(CANOPY_BUILD_TESTS "Build the ctest suite" ON)

# Warnings for Canopy's own targets. Vulkan code initialises structs as {sType} and relies on the
# zero-initialisation of the rest, which -Wmissing-field-initializers would flag on every struct.
set(CANOPY_WARNINGS -Wall -Wextra -Wno-missing-field-initializers)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(EmbedShaders)
include(GNUInstallDirs)

find_package(VulkanHeaders CONFIG REQUIRED)
find_package(glm CONFIG REQUIRED)
find_path(VOLK_INCLUDE_DIR volk.h REQUIRED)

add_subdirectory(module)
# The runner, the samples' renderer and the tests read glTF and write EXR.
if((CANOPY_BUILD_SAMPLES OR CANOPY_BUILD_TESTS) AND NOT (CANOPY_WITH_GLTF AND CANOPY_WITH_EXR))
  message(STATUS "Canopy: samples and tests need CANOPY_WITH_GLTF and CANOPY_WITH_EXR; building the libraries only")
  set(CANOPY_BUILD_SAMPLES OFF)
  set(CANOPY_BUILD_TESTS OFF)
endif()
if(CANOPY_BUILD_SAMPLES)
  add_subdirectory(samples)
endif()
if(CANOPY_BUILD_TESTS)
  enable_testing()
  add_subdirectory(ctest)
endif()

# ---- install + package config ----
include(CMakePackageConfigHelpers)
install(DIRECTORY include/canopy DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY glsl/ DESTINATION ${CMAKE_INSTALL_DATADIR}/canopy/glsl FILES_MATCHING PATTERN "canopy_*.glsl")
install(EXPORT CanopyTargets NAMESPACE canopy:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Canopy)
configure_package_config_file(cmake/CanopyConfig.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/CanopyConfig.cmake"
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Canopy)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/CanopyConfigVersion.cmake" COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/CanopyConfig.cmake" "${CMAKE_CURRENT_BINARY_DIR}/CanopyConfigVersion.cmake"
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/Canopy)
