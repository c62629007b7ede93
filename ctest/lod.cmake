# Foliage level of detail (issue 17; docs/lod.md): the leaf order and the level choice on the CPU
# (test_lod), the light pass's count weight and leaf growth against the ray reference on the GPU
# (test_lod_light).
canopy_add_test(NAME test_lod SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_lod.cpp LABELS stability)
