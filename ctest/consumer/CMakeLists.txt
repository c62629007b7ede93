# A tiny external project: finds an installed Canopy and links canopy::canopy only.
cmake_minimum_required(VERSION 3.25)
project(CanopyConsumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(Canopy CONFIG REQUIRED)
add_executable(canopy_consumer main.cpp)
target_link_libraries(canopy_consumer PRIVATE canopy::canopy)
# The config exposes where the includable shading code lives.
if(NOT EXISTS "${CANOPY_GLSL_DIR}" OR NOT EXISTS "${CANOPY_INCLUDE_DIR}/canopy/canopy.h")
  message(FATAL_ERROR "CanopyConfig: CANOPY_GLSL_DIR (${CANOPY_GLSL_DIR}) or CANOPY_INCLUDE_DIR (${CANOPY_INCLUDE_DIR}) is wrong")
endif()
