# canopy_host_integration: an engine-style host written with plain volk (its own instance,
# device, queue and frame loop; not VulkanHost) that drives Canopy's instanced light pass for a sun
# and a spot over four trees in its own buffers, and shades them with its own shaders (shaders/,
# compiled at build time, including Canopy's glsl/canopy_lights.glsl). Run as a ctest; its code is
# docs/integration.md's walkthrough (ctest: integration_walkthrough).
add_executable(canopy_host_integration ${CMAKE_CURRENT_LIST_DIR}/main.cpp ${CMAKE_CURRENT_LIST_DIR}/../common/volk_impl.c)
target_include_directories(canopy_host_integration SYSTEM PRIVATE ${VOLK_INCLUDE_DIR})
target_compile_definitions(canopy_host_integration PRIVATE VK_NO_PROTOTYPES)
# canopy::scene only for the demo tree it draws (an engine brings its own foliage).
target_link_libraries(canopy_host_integration PRIVATE canopy::canopy canopy::scene ${CMAKE_DL_LIBS})
target_compile_options(canopy_host_integration PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${CANOPY_WARNINGS}>)
canopy_embed_shaders(TARGET canopy_host_integration
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/shaders/host_leaves.vert ${CMAKE_CURRENT_LIST_DIR}/shaders/host_leaves.frag
  INCLUDE_DIRS ${PROJECT_SOURCE_DIR}/glsl ${PROJECT_SOURCE_DIR}/include)
