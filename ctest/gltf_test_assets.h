// glTF files built by the tests, independent of the loader: a JSON + binary writer, a PNG encoder
// that stores every texel, and test trees (made-up assets whose mesh and material names mean
// nothing, the embedded procedural tree written out as glTF). Shared by test_gltf and test_gltf_valid.
#pragma once

#include <canopy/scene.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace canopy::test {

using json = nlohmann::json;

void writeBytes(const std::filesystem::path& path, const void* data, size_t size);
std::vector<uint8_t> readBytes(const std::filesystem::path& path);
// The JSON of a .gltf, or of a .glb's JSON chunk.
json readGltfJson(const std::filesystem::path& path);

// A GLB container: `doc` (with buffers[0].byteLength set to the chunk's size) and `bin` as its BIN chunk.
std::vector<uint8_t> glbBytes(json doc, const std::vector<uint8_t>& bin);

// 8-bit RGBA PNG with stored (uncompressed) deflate blocks: the decoder must return these texels.
std::vector<uint8_t> encodePng(uint32_t w, uint32_t h, const std::vector<uint8_t>& rgba);

struct GltfBuilder {
    json doc = {{"asset", {{"version", "2.0"}}}, {"scenes", json::array({json{{"nodes", json::array()}}})}, {"scene", 0},
                {"nodes", json::array()}, {"meshes", json::array()}, {"accessors", json::array()},
                {"bufferViews", json::array()}, {"materials", json::array()}};
    std::vector<uint8_t> bin;

    int view(const void* data, size_t size, int target = 0, int stride = 0);
    int accessor(int bufferView, int componentType, size_t count, const char* type);
    // Float accessor; VEC3 ones get min/max (required for POSITION).
    int floats(const std::vector<float>& v, const char* type, int comps);
    int indices(const std::vector<uint32_t>& idx);
    int indices(const std::vector<uint16_t>& idx);
    int indices(const std::vector<uint8_t>& idx);
    int material(json m);
    // A mesh with one primitive; returns the mesh index.
    int mesh(const std::string& name, json attributes, int indicesAccessor, int materialIndex, int mode = -1);
    int node(json n, bool root);
    // An image stored in the binary (bufferView + mimeType); returns the texture index.
    int embeddedPngTexture(const std::vector<uint8_t>& png);
    // Writes dir/name as .glb (embedded) or .gltf + external name.bin.
    std::filesystem::path write(const std::filesystem::path& dir, const std::string& name, bool glb) const;
};

struct MeshData {
    std::vector<float> positions, normals, uvs;
    std::vector<uint32_t> indices;
    json attributes(GltfBuilder& b) const;  // POSITION, NORMAL, TEXCOORD_0 (those present)
};

// `count` square cards of edge `size`, 4 vertices each, centres in the ellipsoid (centre, radii),
// random orientations; deterministic per seed.
MeshData leafCards(uint32_t count, glm::vec3 centre, glm::vec3 radii, float size, uint32_t seed);
// A closed tapered cylinder with caps (positions shared exactly between side and caps).
MeshData closedCylinder(glm::vec3 base, float height, float radius, int segments);
// A closed UV sphere (a stylised crown).
MeshData closedSphere(glm::vec3 centre, glm::vec3 radii, int rings, int segments);
// A closed axis-aligned box.
MeshData closedBox(glm::vec3 lo, glm::vec3 hi);
// A horizontal n x n grid of half-size `half` at y = f(x, z).
MeshData heightGrid(float half, int n, float amplitude);
MeshData fromPrimitive(const scene::Primitive& p);

// How the made-up tree's leaves say they are foliage (the only thing that does: every mesh is
// "Object_<i>" and every material "Material.00<i>").
enum class FoliageEvidence { AlphaTexture, CardGeometry, DiffuseTransmission };
// Object_0: leaves; Object_1: a trunk (closed cylinder) reaching into the crown; Object_2: the
// ground (a flat plane, or with `terrain` a hilly grid far wider than the crown); Object_3: a rock
// (closed box) on the ground away from the tree.
std::filesystem::path writeMadeUpTree(const std::filesystem::path& dir, const std::string& name, FoliageEvidence evidence, bool glb,
                                      bool terrain = false);
// The embedded procedural tree (its trunk, leaves and ground) as glTF with meaningless names.
std::filesystem::path writeProceduralTreeAsGltf(const std::filesystem::path& dir, const std::string& name, bool glb,
                                                uint32_t leaves = 600);

// Where one tree of an instanced forest stands: position, yaw (radians about +Y), uniform scale.
struct Placement {
    glm::vec3 at;
    float yaw, scale;
};
// rows x rows placements 5 m apart around the origin, yaws and scales varied.
std::vector<Placement> gridPlacements(int rows);
// One 300-leaf procedural tree (trunk + leaves) placed at every placement, on a 40 m ground, as a
// .glb: with a parent node per tree (node instancing) or with EXT_mesh_gpu_instancing on the trunk
// and leaves nodes (`gpuInstancing`).
std::filesystem::path writeInstancedForest(const std::filesystem::path& dir, const std::string& name, bool gpuInstancing,
                                           const std::vector<Placement>& trees);

// The same with its tree and layout chosen: `leaves` leaves and `branches` branches per tree, the
// instanced nodes under one parent node translated by `parentOffset` (glTF composes it with every
// instance), the 40 m ground (under the parent) or none.
struct InstancedForestLayout {
    bool gpuInstancing = true;
    uint32_t leaves = 300, branches = 9;
    glm::dvec3 parentOffset{0.0};
    bool ground = true;
};
std::filesystem::path writeInstancedForest(const std::filesystem::path& dir, const std::string& name, const std::vector<Placement>& trees,
                                           const InstancedForestLayout& layout);
// `count` placements on a square grid `spacing` apart (columns = ceil(sqrt(count))), its corner at
// the origin, rows along +z; yaws and scales varied as gridPlacements'.
std::vector<Placement> squarePlacements(size_t count, float spacing);

}  // namespace canopy::test
