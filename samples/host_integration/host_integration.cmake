# canopy_host_integration: an engine-style host written with plain volk (its own instance,
# device, queue and frame loop; not VulkanHost) that drives Canopy's light pass. Run as a ctest.
add_executable(canopy_host_integration ${CMAKE_CURRENT_LIST_DIR}/main.cpp ${CMAKE_CURRENT_LIST_DIR}/../common/volk_impl.c)
target_include_directories(canopy_host_integration SYSTEM PRIVATE ${VOLK_INCLUDE_DIR})
target_compile_definitions(canopy_host_integration PRIVATE VK_NO_PROTOTYPES)
# canopy::scene only for the demo tree it draws (an engine brings its own foliage).
target_link_libraries(canopy_host_integration PRIVATE canopy::canopy canopy::scene ${CMAKE_DL_LIBS})
target_compile_options(canopy_host_integration PRIVATE ${CANOPY_WARNINGS})
