# Foliage level of detail (issue 17; docs/lod.md): the leaf order and the level choice on the CPU
# (test_lod), the light pass's count weight and leaf growth against the ray reference on the GPU
# (test_lod_light).
canopy_add_test(NAME test_lod SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_lod.cpp LABELS stability)
canopy_add_test(NAME test_lod_light
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_lod_light.cpp ${CMAKE_CURRENT_LIST_DIR}/light_map_compare.cpp
  LIBS canopy_reference canopy_test_support GPU LABELS stability)
