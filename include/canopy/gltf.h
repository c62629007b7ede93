// canopy::gltf — glTF 2.0 (.gltf / .glb) import into the CPU scene model and export of baked
// per-vertex ambient terms. Built on tinygltf; no exception escapes these functions.
// What is read, what is ignored and how a baked file is laid out: docs/assets.md.
#pragma once

#include <canopy/canopy.h>
#include <canopy/scene.h>

#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace canopy::gltf {

struct LoadOptions {
    // Classification (scene::classifyScene): name hints and the user's overrides.
    scene::ClassifyRules rules;
    // Transparency of foliage materials without KHR_materials_diffuse_transmission.
    float defaultLeafTransparency = 0.3f;
    bool loadTextures = true;  // decode images (needed for alpha masks); false skips decoding
    // Instancing (issue 13): a glTF primitive drawn by several nodes or by EXT_mesh_gpu_instancing
    // becomes ONE object-space primitive of an instance set (scene::InstanceSet: one transform per
    // instance) instead of one world-space copy per instance; sets placed alike (the same number of
    // instances, one constant transform between them, e.g. a tree's trunk and leaves under one parent
    // node) become one tree asset. Classification and leaves are decided as without it; the saved
    // file keeps the instances sharing their mesh. false (default): every instance flattened.
    bool keepInstances = false;
};

// Loads `path` (.gltf or .glb, detected by the file's magic bytes) into `out`, flattened to world
// space: one scene::Primitive per glTF primitive per node instance (EXT_mesh_gpu_instancing
// instances expanded likewise), vertices in the file's order (no welding or reordering, so results
// can be written back per original vertex). Every index in the file is range-checked first; a bad
// one is an error naming its JSON path and value ("meshes[0].primitives[1].material: 99 is out of
// range (3 materials)"). Surfaces are classified by scene::classifyScene (with `options.rules`);
// leaves come from the _LEAF_ID attribute when present, else from connected components
// (scene::splitLeaves). Baked attributes (_CANOPY_AO, _CANOPY_AO_BACK, _CANOPY_VISIBILITY; COLOR_0
// as the front term when only _CANOPY_AO_BACK is present) fill ambientFront/ambientBack/visibility;
// the classes and bake settings a baked file recorded are read back.
// Non-fatal problems (missing or undecodable textures, and one line naming everything the file
// uses that is not supported) are added to Scene::warnings. Errors return InvalidArgument with
// `*error` = "<path>: <problem>". A scene without foliage is not an error.
Result loadScene(const std::string& path, const LoadOptions& options, scene::Scene* out, std::string* error);

// loadScene on `size` bytes in memory (a .gltf or .glb image). `name` stands for the path: it
// starts every error message and its directory resolves external buffer/image URIs.
Result loadSceneFromMemory(const void* data, size_t size, const std::string& name, const LoadOptions& options, scene::Scene* out,
                           std::string* error);

struct SaveOptions {
    // The name the output will have in the end when `outputPath` is a temporary the caller renames:
    // the files written beside a .gltf are named after it (FINAL_STEM.bin). Empty: outputPath.
    std::string finalPath;
    // Where the files beside a .gltf output (its .bin, copies of external images) are written: given
    // a file's final path, returns the temporary to write it into; the caller then moves it into
    // place together with its other outputs, or removes it (`canopy bake` hands out its staged
    // outputs' temporaries). Empty: saveScene uses temporaries of its own and moves them into place
    // itself, before the main file.
    std::function<std::string(const std::string& finalPath)> stageSideFile;
    // Settings of the bake to record in the file (extras.canopy.bake): name -> value, written as
    // JSON when the text parses as JSON (a number, an array), else as a string.
    std::vector<std::pair<std::string, std::string>> bakeSettings;
};

// Re-reads `inputPath` and writes it to `outputPath` with what `scene` (from loadScene(inputPath))
// adds; docs/assets.md ("The baked file") has the layout. .glb: one file, buffers and images
// embedded. .gltf: the JSON, FINAL_STEM.bin beside it, and the input's external images copied
// beside it under their relative URIs (images embedded in the input go into the .bin).
// Per foliage primitive with baked data: the front term in _CANOPY_AO (VEC3 float, HDR), the back
// term in _CANOPY_AO_BACK, visible pixel counts in _CANOPY_VISIBILITY (VEC2 float), and, when the
// input primitive had no COLOR_0 of its own, a COLOR_0 in [0, 1] = front / scale with the scale in
// that accessor's extras.canopy.scale. Every primitive records its class and reason in
// extras.canopy; the file records the generator and `options.bakeSettings` in extras.canopy;
// asset.generator names Canopy and its version, the input's asset (copyright, extras) is kept.
// A mesh drawn by several nodes is split: the first node keeps it, each further node gets a copy
// (same geometry accessors) carrying its own baked values; EXT_mesh_gpu_instancing instances with
// baked foliage become child nodes the same way. Every file is written to a temporary name and
// renamed, so a failure leaves no partial output.
Result saveScene(const std::string& inputPath, const scene::Scene& scene, const std::string& outputPath, std::string* error);
Result saveScene(const std::string& inputPath, const scene::Scene& scene, const std::string& outputPath, const SaveOptions& options,
                 std::string* error);

// Writes `scene` itself as a new .glb, without an input file (module/io/gltf_write_scene.cpp): one
// mesh and node per primitive in world space (positions as they are -- e.g. posed by
// scene::poseScene, which `canopy render --save-posed` does), NORMAL, TEXCOORD_0, _LEAF_ID (FLOAT) on
// foliage, 32-bit indices, the materials' factors (base colour, alpha mode and cutoff, double-sided,
// the leaf transparency as KHR_materials_diffuse_transmission) and each primitive's class in
// extras.canopy, so loadScene reads the same positions, leaves and classes back. No textures.
// `generatorNote` is added to asset.generator ("posed by the wind at t = 2 s"). Atomic: a failure
// leaves nothing. InvalidArgument with *error naming the path for any other extension or a failed write.
Result saveSceneGeometry(const scene::Scene& scene, const std::string& path, const std::string& generatorNote, std::string* error);

}  // namespace canopy::gltf
