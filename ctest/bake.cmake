# The bake (paper sect. 3.1): ID cube raster + count pass against the CPU ray caster and analytic
# counts (GPU), and Eq. 3 against hand-computed values (CPU).
canopy_add_test(NAME test_bake SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_bake.cpp LIBS canopy_reference GPU)
canopy_add_test(NAME test_ambient SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_ambient.cpp)
