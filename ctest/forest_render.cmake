# Forests through the sample renderer (issue 13, phase B): glTF instancing (node and
# EXT_mesh_gpu_instancing) as real instances, geometry bytes against the instance count, and the
# stability cases (zero/negative/huge scales, 10,000 instances at 1e4 m, a camera in a crown).
if(CANOPY_WITH_GLTF)
  canopy_add_test(NAME test_forest_render SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_forest_render.cpp
    LIBS canopy_sample_renderer canopy::gltf canopy_gltf_test_assets GPU LABELS stability)
endif()
