# canopy_sample_renderer: the host-side scene renderer (baseline shadow-mapped Lambert; Canopy
# lighting once the light pass is in), PNG/EXR image I/O. Included by samples/CMakeLists.txt.

add_library(canopy_sample_renderer STATIC
  ${CMAKE_CURRENT_LIST_DIR}/scene_renderer.cpp
  ${CMAKE_CURRENT_LIST_DIR}/scene_bake.cpp
  ${CMAKE_CURRENT_LIST_DIR}/image_io.cpp)
target_include_directories(canopy_sample_renderer PUBLIC ${CMAKE_CURRENT_LIST_DIR} PRIVATE /usr/include/stb)
target_link_libraries(canopy_sample_renderer PUBLIC canopy_sample_host canopy::canopy canopy::scene PRIVATE canopy::exr canopy::files)
target_compile_options(canopy_sample_renderer PRIVATE ${CANOPY_WARNINGS})
canopy_embed_shaders(TARGET canopy_sample_renderer
  INCLUDE_DIRS ${PROJECT_SOURCE_DIR}/glsl ${PROJECT_SOURCE_DIR}/include
  SOURCES
    ${PROJECT_SOURCE_DIR}/glsl/scene_shadow.vert
    ${PROJECT_SOURCE_DIR}/glsl/scene_shadow.frag
    ${PROJECT_SOURCE_DIR}/glsl/scene_main.vert
    ${PROJECT_SOURCE_DIR}/glsl/scene_main.frag)
