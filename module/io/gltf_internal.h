// canopy::gltf internals shared by its files (not installed):
//   gltf_read.cpp   the file read and checked: regular files, GLB container, JSON checks, tinygltf, accessors
//   gltf_check.cpp  checks on the raw JSON: every index, required extensions, the "not supported" line
//   gltf_load.cpp   import into the scene model (loadScene)
//   gltf_io.cpp     export of a baked scene (saveScene)
#pragma once

#include <canopy/canopy.h>
#include <tiny_gltf.h>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <exception>
#include <map>
#include <new>
#include <string>
#include <vector>

namespace canopy::gltf::detail {

using json = nlohmann::json;

// A failure carrying the message that follows "<path>: ".
struct LoadError {
    std::string message;
};

// The one exception boundary of loading and saving: runs `body`; whatever it throws becomes a Result
// and a message "<name>: <why>" (`context` appended to a LoadError's, e.g. " (input a.gltf)";
// `doing`: "loading" / "saving"). No exception leaves it.
template <typename Body>
Result guardedCall(const std::string& name, const char* doing, const std::string& context, std::string* error, Body&& body) {
    try {
        body();
        return Result::Success;
    } catch (const LoadError& e) {
        if (error) *error = name + ": " + e.message + context;
    } catch (const std::bad_alloc&) {
        if (error) *error = name + ": out of memory while " + doing;
        return Result::OutOfHostMemory;
    } catch (const std::exception& e) {
        if (error) *error = name + ": " + e.what();
    } catch (...) {
        if (error) *error = name + ": unknown failure while " + doing;
    }
    return Result::InvalidArgument;
}

// Limits on hostile input: far beyond any real tree asset, small enough that a tiny file cannot make
// the loader allocate gigabytes or run for minutes.
constexpr uint64_t kMaxFileBytes = uint64_t(1) << 31;      // tinygltf takes the size as unsigned int
constexpr size_t kMaxAccessorElements = size_t(1) << 26;  // per accessor (67M vertices or indices)
constexpr size_t kMaxSceneVertices = size_t(1) << 27;     // flattened over all node instances
// Mesh instances in one file, node instancing and EXT_mesh_gpu_instancing together: 2^24 = 16.8 M,
// 1 GiB of the scene's float transforms. An EXT_mesh_gpu_instancing instance is >= 12 bytes of the
// file's own buffers; what a renderer can draw is its own limit (the light pass's instance ring,
// InstancedLightPassDesc.maxInstances, docs/forest.md).
constexpr size_t kMaxInstances = size_t(1) << 24;
constexpr size_t kMaxFlattenedInstances = size_t(1) << 16;  // world-space copies when instances are not kept
// The node graph is a DAG (a node may have many parents): a tiny file can name 2^40 paths. The
// walk's node visits (a node under two parents counts twice) are bounded by the file's node count
// times this.
constexpr size_t kMaxVisitsPerNode = 64;
constexpr size_t kMaxNodeDepth = 1024;                     // node hierarchy depth (the walk recurses)
constexpr size_t kMaxJsonNesting = 512;                    // tinygltf parses extras/extensions recursively

// ---- gltf_check.cpp ----

// Every index in the document (scene, node, mesh, accessor, bufferView, buffer, material, texture,
// image, sampler, skin, camera, animation sampler, and the texture references inside material
// extensions) checked against the array it points into. Returns "" when all are in range, else one
// problem "<JSON path>: <what>", e.g. "meshes[0].primitives[1].material: 99 is out of range (3 materials)".
std::string checkIndices(const json& document);

// Extensions the loader reads (fully, or as far as docs/assets.md says).
bool extensionSupported(const std::string& name);

// The first extension in extensionsRequired that the loader does not read, or "".
std::string unsupportedRequiredExtension(const json& document);

// What the file uses that the loader ignores, as one line ("" when nothing):
// "extension KHR_lights_punctual; emission (2 materials); animations (3); ...".
std::string unsupportedFeatures(const json& document);

// ---- gltf_read.cpp ----

// Reads a regular file only: a FIFO, a device or /proc file would block or never end.
bool readRegularFile(const std::string& path, std::vector<unsigned char>* bytes, std::string* problem);

// How images are handled while parsing: decoded (a failure is a warning, not a failed load), or
// kept as the encoded bytes (for saving).
struct ImageLoadState {
    bool decode = true;                                 // false: keep the encoded bytes (for saving)
    std::vector<std::string>* warnings = nullptr;
    std::map<int, std::vector<unsigned char>> encoded;  // image index -> original bytes (decode == false)
    std::vector<int> undecodable;                       // images already reported
};

// tinygltf's image writer: nothing is ever encoded (images are embedded or kept as files).
bool writeImageCallback(const std::string*, const std::string*, const tinygltf::Image*, bool, std::string*, void*);

// Parses `bytes` (the contents of `path`) into `model` after the JSON checks; `documentOut` keeps
// the parsed JSON (extras are read from it). Fails with a message for invalid files; with
// `warnings`, tinygltf's warnings and the one "not supported" line are added there.
bool parseModel(const std::vector<unsigned char>& bytes, const std::string& path, ImageLoadState* images, tinygltf::Model* model,
                std::vector<std::string>* warnings, std::string* problem, json* documentOut = nullptr);

// One accessor, checked to lie inside its bufferView and buffer.
struct AccessorView {
    const unsigned char* base = nullptr;  // null: no bufferView, all zeros (glTF allows this)
    size_t stride = 0, count = 0;
    int componentType = 0, components = 0;
    bool normalized = false;

    double component(size_t element, int c) const;  // as a number, normalised when the accessor says so
    uint32_t integer(size_t element) const;          // as an unsigned index or id
};

// Checks accessor `index` lies inside its bufferView and buffer; `what` names it in messages.
AccessorView viewAccessor(const tinygltf::Model& model, int index, const std::string& what);

// translation * rotation * scale; the quaternion (x, y, z, w) is normalised, a zero one is the identity.
glm::dmat4 trsMatrix(const glm::dvec3& translation, const glm::dvec4& rotationXyzw, const glm::dvec3& scale);
// A node's local matrix (matrix, or translation * rotation * scale).
glm::dmat4 localMatrix(const tinygltf::Node& node);

// A node's EXT_mesh_gpu_instancing accessors, checked (inside their buffers, VEC3 / VEC4, one count,
// at most kMaxInstances); count 0 without the extension. `path` is
// "nodes[N].extensions.EXT_mesh_gpu_instancing.attributes." for messages.
struct GpuInstanceAccessors {
    AccessorView views[3];  // TRANSLATION, ROTATION, SCALE (count 0: absent)
    size_t count = 0;
    std::string path;
    // Instance i as the file stores it: rotation (x, y, z, w), unnormalised; absent attributes give
    // the identity's part.
    void trs(size_t i, glm::dvec3* translation, glm::dvec4* rotation, glm::dvec3* scale) const;
};
GpuInstanceAccessors gpuInstanceAccessors(const tinygltf::Model& model, int node);

// A node's EXT_mesh_gpu_instancing instances as TRS-only nodes (empty without the extension).
std::vector<tinygltf::Node> gpuInstances(const tinygltf::Model& model, int node);

}  // namespace canopy::gltf::detail
