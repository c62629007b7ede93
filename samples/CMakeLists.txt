# Host-side code, built on the Canopy libraries:
#   canopy_sample_host      an engine-style Vulkan host (VulkanHost; volk is linked here, in the host,
#                           never in Canopy) and the host-side graphics-pipeline builder
#   canopy_sample_image     PNG / EXR image files
#   canopy_sample_renderer  the persistent sample renderer (renderer/renderer.cmake)
#   canopy_runner           the `canopy` command line (canopy/runner.cmake)
#   canopy_host_integration the host contract shown with plain volk (host_integration/)
# Third-party headers (volk, stb) are SYSTEM include directories: the project's warnings are for
# the project's code.
add_library(canopy_sample_host STATIC common/vulkan_host.cpp common/pipeline_builder.cpp common/spirv_specialize.cpp
            common/volk_impl.c)
target_include_directories(canopy_sample_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_include_directories(canopy_sample_host SYSTEM PUBLIC ${VOLK_INCLUDE_DIR})
target_compile_definitions(canopy_sample_host PUBLIC VK_NO_PROTOTYPES)
# SPIRV-Tools' optimiser (Debian's spirv-tools, already the build's SPIR-V validator) specialises the
# renderer's large shaders before the driver compiles them (common/spirv_specialize.h).
find_package(SPIRV-Tools-opt CONFIG REQUIRED)
target_link_libraries(canopy_sample_host PUBLIC canopy::canopy ${CMAKE_DL_LIBS} PRIVATE SPIRV-Tools-opt)
target_compile_options(canopy_sample_host PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${CANOPY_WARNINGS}>)

add_library(canopy_sample_image STATIC common/image_io.cpp)
target_include_directories(canopy_sample_image PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_include_directories(canopy_sample_image SYSTEM PRIVATE /usr/include/stb)
target_link_libraries(canopy_sample_image PRIVATE canopy::exr canopy::files)
target_compile_options(canopy_sample_image PRIVATE ${CANOPY_WARNINGS})

include(${CMAKE_CURRENT_SOURCE_DIR}/renderer/renderer.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/canopy/runner.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/host_integration/host_integration.cmake)
