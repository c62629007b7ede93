# Wind (issue 14): glsl/canopy_wind.glsl on the GPU against its CPU twin (a test-only compute shader,
# glsl/wind_eval.comp), posed light maps against the reference ray caster on the CPU-posed geometry,
# the wind weights, and the stability cases (strength 0, huge strength, t = 1e7 s).
canopy_add_test(NAME test_wind SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_wind.cpp ${CMAKE_CURRENT_LIST_DIR}/light_map_compare.cpp
  LIBS canopy_reference canopy_test_support canopy::gltf GPU LABELS stability)
canopy_embed_shaders(TARGET test_wind
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/glsl/wind_eval.comp
  INCLUDE_DIRS ${PROJECT_SOURCE_DIR}/glsl ${PROJECT_SOURCE_DIR}/include)
