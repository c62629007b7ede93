// canopy::gltf internals shared by the loader/saver (gltf_io.cpp) and the checks on the raw JSON
// (gltf_check.cpp). Not installed.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace canopy::gltf::detail {

// Every index in the document (scene, node, mesh, accessor, bufferView, buffer, material, texture,
// image, sampler, skin, camera, animation sampler, and the texture references inside material
// extensions) checked against the array it points into. Returns "" when all are in range, else one
// problem "<JSON path>: <what>", e.g. "meshes[0].primitives[1].material: 99 is out of range (3 materials)".
std::string checkIndices(const nlohmann::json& document);

// Extensions the loader reads (fully, or as far as docs/assets.md says).
bool extensionSupported(const std::string& name);

// The first extension in extensionsRequired that the loader does not read, or "".
std::string unsupportedRequiredExtension(const nlohmann::json& document);

// What the file uses that the loader ignores, as one line ("" when nothing):
// "extension KHR_lights_punctual; emissive (2 materials); animations (3); ...".
std::string unsupportedFeatures(const nlohmann::json& document);

}  // namespace canopy::gltf::detail
