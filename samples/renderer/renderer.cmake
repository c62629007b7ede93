# canopy_sample_renderer: the persistent sample renderer (scene_renderer.h; its parts are listed in
# docs/architecture.md, "Sample renderer") and, beside it for now, the render-time bake driver
# (common/scene_bake.cpp). Its shaders (glsl/scene_*) include glsl/canopy_lighting.glsl.
# Included by samples/CMakeLists.txt.
add_library(canopy_sample_renderer STATIC
  ${CMAKE_CURRENT_LIST_DIR}/camera.cpp
  ${CMAKE_CURRENT_LIST_DIR}/device_objects.cpp
  ${CMAKE_CURRENT_LIST_DIR}/foliage_assets.cpp
  ${CMAKE_CURRENT_LIST_DIR}/frame_plan.cpp
  ${CMAKE_CURRENT_LIST_DIR}/impostor_atlas.cpp
  ${CMAKE_CURRENT_LIST_DIR}/impostor_stage.cpp
  ${CMAKE_CURRENT_LIST_DIR}/light_stage.cpp
  ${CMAKE_CURRENT_LIST_DIR}/crown_bounce.cpp
  ${CMAKE_CURRENT_LIST_DIR}/far_caster_tiles.cpp
  ${CMAKE_CURRENT_LIST_DIR}/lod_draws.cpp
  ${CMAKE_CURRENT_LIST_DIR}/lod_stage.cpp
  ${CMAKE_CURRENT_LIST_DIR}/main_pass.cpp
  ${CMAKE_CURRENT_LIST_DIR}/pipelines.cpp
  ${CMAKE_CURRENT_LIST_DIR}/readback.cpp
  ${CMAKE_CURRENT_LIST_DIR}/scene_geometry.cpp
  ${CMAKE_CURRENT_LIST_DIR}/scene_lights.cpp
  ${CMAKE_CURRENT_LIST_DIR}/scene_renderer.cpp
  ${CMAKE_CURRENT_LIST_DIR}/scene_resources.cpp
  ${CMAKE_CURRENT_LIST_DIR}/shadow_cascades.cpp
  ${CMAKE_CURRENT_LIST_DIR}/wind_stream.cpp
  ${CMAKE_CURRENT_LIST_DIR}/../common/scene_bake.cpp
  ${CMAKE_CURRENT_LIST_DIR}/../common/pose_bake.cpp)
set(renderer_shaders scene_shadow.vert scene_shadow.frag scene_main.vert scene_main.frag impostor_main.vert impostor_main.frag)
list(TRANSFORM renderer_shaders PREPEND ${PROJECT_SOURCE_DIR}/glsl/)
canopy_embed_shaders(TARGET canopy_sample_renderer SOURCES ${renderer_shaders}
  INCLUDE_DIRS ${PROJECT_SOURCE_DIR}/glsl ${PROJECT_SOURCE_DIR}/include)
target_include_directories(canopy_sample_renderer PUBLIC ${CMAKE_CURRENT_LIST_DIR})
target_link_libraries(canopy_sample_renderer PUBLIC canopy_sample_host canopy_sample_image canopy::canopy canopy::scene)
# nlohmann-json: the features report (frame_plan.cpp featuresJson), written as the runner writes its JSON.
find_package(nlohmann_json CONFIG REQUIRED)
target_link_libraries(canopy_sample_renderer PRIVATE nlohmann_json::nlohmann_json)
target_compile_options(canopy_sample_renderer PRIVATE ${CANOPY_WARNINGS})
