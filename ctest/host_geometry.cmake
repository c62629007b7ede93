# Engine-owned geometry (issue 14, item 1): the light pass and the bake reading the host's VkBuffers
# in place (every HostGeometryDesc attribute from one interleaved host vertex), plain and under
# synchronization validation; and test_sync_hazard, the dedicated negative run: the same frames
# without the host's barrier must produce SYNC-HAZARD-READ-AFTER-WRITE (its own host, sync on).
add_library(canopy_host_geometry_fixture STATIC ${CMAKE_CURRENT_LIST_DIR}/host_geometry_fixture.cpp)
target_include_directories(canopy_host_geometry_fixture PUBLIC ${CMAKE_CURRENT_LIST_DIR})
target_link_libraries(canopy_host_geometry_fixture PUBLIC canopy_test_support canopy::scene)
target_compile_options(canopy_host_geometry_fixture PRIVATE ${CANOPY_WARNINGS})
canopy_add_test(NAME test_host_geometry SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_host_geometry.cpp
  ${CMAKE_CURRENT_LIST_DIR}/light_map_compare.cpp
  LIBS canopy_reference canopy_host_geometry_fixture GPU)
canopy_add_test(NAME test_sync_hazard SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_sync_hazard.cpp
  LIBS canopy_host_geometry_fixture LABELS gpu sync)
