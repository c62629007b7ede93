# Host-side code: an engine-style Vulkan host (volk linked here), the scene renderer that lights
# with Canopy (its shaders include glsl/canopy_lighting.glsl), the `canopy` runner and the
# host-integration example.
add_library(canopy_sample_host STATIC common/vulkan_host.cpp common/volk_impl.c)
target_include_directories(canopy_sample_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common ${VOLK_INCLUDE_DIR})
target_compile_definitions(canopy_sample_host PUBLIC VK_NO_PROTOTYPES)
target_link_libraries(canopy_sample_host PUBLIC canopy::canopy ${CMAKE_DL_LIBS})

include(${CMAKE_CURRENT_SOURCE_DIR}/common/renderer.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/canopy/runner.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/host_integration/host_integration.cmake)
