# canopy_sample_renderer: the persistent sample renderer (scene_renderer.h; its parts are listed in
# docs/architecture.md, "Sample renderer") and, beside it for now, the render-time bake driver
# (common/scene_bake.cpp). Its shaders (glsl/scene_*) include glsl/canopy_lighting.glsl.
# Included by samples/CMakeLists.txt.
add_library(canopy_sample_renderer STATIC
  ${CMAKE_CURRENT_LIST_DIR}/camera.cpp
  ${CMAKE_CURRENT_LIST_DIR}/device_objects.cpp
  ${CMAKE_CURRENT_LIST_DIR}/frame_plan.cpp
  ${CMAKE_CURRENT_LIST_DIR}/light_stage.cpp
  ${CMAKE_CURRENT_LIST_DIR}/main_pass.cpp
  ${CMAKE_CURRENT_LIST_DIR}/pipelines.cpp
  ${CMAKE_CURRENT_LIST_DIR}/readback.cpp
  ${CMAKE_CURRENT_LIST_DIR}/scene_geometry.cpp
  ${CMAKE_CURRENT_LIST_DIR}/scene_renderer.cpp
  ${CMAKE_CURRENT_LIST_DIR}/scene_resources.cpp
  ${CMAKE_CURRENT_LIST_DIR}/../common/scene_bake.cpp)
target_include_directories(canopy_sample_renderer PUBLIC ${CMAKE_CURRENT_LIST_DIR})
target_link_libraries(canopy_sample_renderer PUBLIC canopy_sample_host canopy_sample_image canopy::canopy canopy::scene)
target_compile_options(canopy_sample_renderer PRIVATE ${CANOPY_WARNINGS})
canopy_embed_shaders(TARGET canopy_sample_renderer
  INCLUDE_DIRS ${PROJECT_SOURCE_DIR}/glsl ${PROJECT_SOURCE_DIR}/include
  SOURCES
    ${PROJECT_SOURCE_DIR}/glsl/scene_shadow.vert
    ${PROJECT_SOURCE_DIR}/glsl/scene_shadow.frag
    ${PROJECT_SOURCE_DIR}/glsl/scene_main.vert
    ${PROJECT_SOURCE_DIR}/glsl/scene_main.frag)
