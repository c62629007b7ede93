// canopy::gltf — glTF 2.0 (.gltf / .glb) import into the CPU scene model and export of baked
// per-vertex ambient terms. Built on tinygltf; no exception escapes these functions.
#pragma once

#include <canopy/canopy.h>
#include <canopy/scene.h>

#include <string>
#include <utility>
#include <vector>

namespace canopy::gltf {

struct LoadOptions {
    scene::ClassifyRules rules;
    // Mesh or material name (exact match) -> class; consulted before the name patterns.
    std::vector<std::pair<std::string, scene::SurfaceClass>> overrides;
    // Transparency of foliage materials without KHR_materials_diffuse_transmission.
    float defaultLeafTransparency = 0.3f;
    bool loadTextures = true;  // decode images (needed for alpha masks); false skips decoding
};

// Loads `path` (.gltf or .glb, detected by the file's magic bytes) into `out`, flattened to world
// space: one scene::Primitive per glTF primitive per node instance, vertices in the file's order
// (no welding or reordering, so results can be written back per original vertex). Leaves come
// from the _LEAF_ID attribute when present, else from connected components (scene::splitLeaves).
// Baked attributes (_CANOPY_AO, _CANOPY_AO_BACK, _CANOPY_VISIBILITY; COLOR_0 as the front term
// when only _CANOPY_AO_BACK is present) fill ambientFront/ambientBack/visibility.
// Non-fatal problems (missing or undecodable textures, skipped non-triangle primitives) are added
// to Scene::warnings. Errors return InvalidArgument with `*error` = "<path>: <problem>".
// A scene without foliage is not an error.
Result loadScene(const std::string& path, const LoadOptions& options, scene::Scene* out, std::string* error);

// loadScene on `size` bytes in memory (a .gltf or .glb image). `name` stands for the path: it
// starts every error message and its directory resolves external buffer/image URIs.
Result loadSceneFromMemory(const void* data, size_t size, const std::string& name, const LoadOptions& options, scene::Scene* out,
                           std::string* error);

// Re-reads `inputPath` and writes it to `outputPath` (.glb binary with embedded buffers and
// images, or .gltf with embedded data URIs; chosen by the output extension) with, for every
// foliage primitive of `scene` that carries baked data: the front term in COLOR_0 (VEC3 float),
// or in _CANOPY_AO when the input primitive already had COLOR_0; the back term in _CANOPY_AO_BACK
// (VEC3 float); visible pixel counts in _CANOPY_VISIBILITY (VEC2 float). `scene` must come from
// loadScene(inputPath). A mesh drawn by several nodes is split: the first node keeps it, each further
// node gets a copy (same geometry accessors) carrying its own baked values. The file is written to a
// temporary name and renamed, so a failure leaves no partial output.
Result saveScene(const std::string& inputPath, const scene::Scene& scene, const std::string& outputPath,
                 std::string* error);

}  // namespace canopy::gltf
