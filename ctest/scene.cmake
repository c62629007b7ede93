# CPU scene side: procedural tree, scene model helpers, glTF and EXR I/O (no GPU needed).
canopy_add_test(NAME test_scene SOURCES test_scene.cpp)
if(CANOPY_WITH_GLTF)
  find_package(nlohmann_json CONFIG REQUIRED)
  canopy_add_test(NAME test_gltf SOURCES test_gltf.cpp LIBS canopy::gltf nlohmann_json::nlohmann_json)
endif()
if(CANOPY_WITH_EXR)
  canopy_add_test(NAME test_exr SOURCES test_exr.cpp LIBS canopy::exr)
endif()
