# The library, in three layers (docs/architecture.md):
#   core/  -> canopy::canopy  what an engine links: context, resources, the bake and light passes,
#             Eq. 3 (ambient term), the shading constants. Vulkan headers, volk's table type, GLM.
#   scene/ -> canopy::scene   the CPU scene model the tools share: classification, leaf splitting,
#             Canopy inputs built from a scene, the bake driver (scene -> Canopy bake -> Eq. 3 ->
#             per-vertex ambient, on the host's Context and submission), the procedural demo tree.
#             Not needed by an engine's renderer; an engine's asset tool may use the bake driver.
#   io/    -> canopy::gltf    glTF 2.0 import/export of a scene (tinygltf)
#             canopy::exr     OpenEXR image I/O (OpenEXR)
#             canopy::files   files written whole or not at all (temporary + rename), for every writer

# ---- core ----
set(volk_table_inc "${CMAKE_CURRENT_BINARY_DIR}/generated/volk_device_table.inc")
add_custom_command(OUTPUT "${volk_table_inc}"
  COMMAND ${CMAKE_COMMAND} -DVOLK_HEADER=${VOLK_INCLUDE_DIR}/volk.h -DOUTPUT=${volk_table_inc}
          -P ${PROJECT_SOURCE_DIR}/cmake/GenerateVolkTable.cmake
  DEPENDS ${VOLK_INCLUDE_DIR}/volk.h ${PROJECT_SOURCE_DIR}/cmake/GenerateVolkTable.cmake)

add_library(canopy STATIC
  core/context.cpp
  core/vk_resources.cpp
  core/geometry_upload.cpp
  core/bake_pass.cpp
  core/ambient_term.cpp
  core/light_pass.cpp
  core/light_frame.cpp
  core/single_tree.cpp
  core/light_cascades.cpp
  core/self_shadow.cpp
  core/foliage_mesh.cpp
  core/lighting_constants.cpp
  core/wind.cpp
  "${volk_table_inc}")
add_library(canopy::canopy ALIAS canopy)
set_target_properties(canopy PROPERTIES EXPORT_NAME canopy)
target_include_directories(canopy
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/core "${CMAKE_CURRENT_BINARY_DIR}/generated")
target_include_directories(canopy SYSTEM PRIVATE ${VOLK_INCLUDE_DIR})
target_link_libraries(canopy PUBLIC Vulkan::Headers glm::glm)
target_compile_definitions(canopy PRIVATE VK_NO_PROTOTYPES)
target_compile_options(canopy PRIVATE ${CANOPY_WARNINGS})
canopy_embed_shaders(TARGET canopy
  INCLUDE_DIRS ${PROJECT_SOURCE_DIR}/glsl ${PROJECT_SOURCE_DIR}/include
  SOURCES
    ${PROJECT_SOURCE_DIR}/glsl/bake_pass.vert
    ${PROJECT_SOURCE_DIR}/glsl/bake_pass.frag
    ${PROJECT_SOURCE_DIR}/glsl/bake_count.comp
    ${PROJECT_SOURCE_DIR}/glsl/light_pass.vert
    ${PROJECT_SOURCE_DIR}/glsl/light_pass.frag)
# The CPU twin of glsl/canopy_wind.glsl must not fuse multiply-adds (the GLSL marks them `precise`).
set_source_files_properties(core/wind.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off")
install(TARGETS canopy EXPORT CanopyTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})

# ---- scene ----
add_library(canopy_scene STATIC
  scene/scene.cpp
  scene/scene_bake.cpp
  scene/classify.cpp
  scene/instancing.cpp
  scene/procedural_tree.cpp
  scene/procedural_forest.cpp
  scene/wind_weights.cpp
  scene/leaf_order.cpp
  scene/lod_level.cpp
  scene/leaf_neighbours.cpp)
add_library(canopy::scene ALIAS canopy_scene)
set_target_properties(canopy_scene PROPERTIES EXPORT_NAME scene)
target_link_libraries(canopy_scene PUBLIC canopy)
target_compile_options(canopy_scene PRIVATE ${CANOPY_WARNINGS})
install(TARGETS canopy_scene EXPORT CanopyTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})

# ---- io ----
# canopy::files: the one atomic-write helper (canopy/atomic_file.h) of the io targets, the samples and
# the runner. Standard library only; not part of canopy::canopy (an engine has its own file layer).
add_library(canopy_files STATIC io/atomic_file.cpp)
add_library(canopy::files ALIAS canopy_files)
set_target_properties(canopy_files PROPERTIES EXPORT_NAME files)
target_include_directories(canopy_files
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_options(canopy_files PRIVATE ${CANOPY_WARNINGS})
install(TARGETS canopy_files EXPORT CanopyTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})

if(CANOPY_WITH_GLTF)
  find_package(TinyGLTF CONFIG REQUIRED)
  find_package(nlohmann_json CONFIG REQUIRED)
  add_library(canopy_gltf STATIC io/gltf_read.cpp io/gltf_check.cpp io/gltf_load.cpp io/gltf_io.cpp io/gltf_write_scene.cpp)
  add_library(canopy::gltf ALIAS canopy_gltf)
  set_target_properties(canopy_gltf PROPERTIES EXPORT_NAME gltf)
  target_link_libraries(canopy_gltf PUBLIC canopy_scene PRIVATE canopy_files TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json)
  target_include_directories(canopy_gltf SYSTEM PRIVATE /usr/include/stb)
  target_compile_options(canopy_gltf PRIVATE ${CANOPY_WARNINGS})
  install(TARGETS canopy_gltf EXPORT CanopyTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endif()

if(CANOPY_WITH_EXR)
  find_package(OpenEXR CONFIG REQUIRED)
  add_library(canopy_exr STATIC io/exr_io.cpp)
  add_library(canopy::exr ALIAS canopy_exr)
  set_target_properties(canopy_exr PROPERTIES EXPORT_NAME exr)
  target_link_libraries(canopy_exr PUBLIC canopy PRIVATE canopy_files OpenEXR::OpenEXR)
  target_compile_options(canopy_exr PRIVATE ${CANOPY_WARNINGS})
  install(TARGETS canopy_exr EXPORT CanopyTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endif()
