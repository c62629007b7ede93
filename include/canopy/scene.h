// CPU scene model shared by the loaders (canopy::gltf), the procedural tree generator, the bake
// tools and the samples' renderer. Part of canopy::canopy (GLM only, no file formats).
#pragma once

#include <canopy/canopy.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace canopy::scene {

enum class SurfaceClass : uint8_t { Foliage, Occluder, Receiver };
const char* surfaceClassName(SurfaceClass c);

enum class AlphaMode : uint8_t { Opaque, Mask, Blend };

struct Texture {
    std::string name;      // URI or image name, for messages
    uint32_t width = 0, height = 0;
    std::vector<uint8_t> rgba;  // 8-bit RGBA, row 0 = top (glTF/PNG order)
};

struct Material {
    std::string name;
    glm::vec4 baseColor{1.f};          // linear RGBA factor
    int baseColorTexture = -1;         // index into Scene::textures, -1 = none
    AlphaMode alphaMode = AlphaMode::Opaque;
    float alphaCutoff = 0.5f;
    bool doubleSided = false;
    bool hasTransmission = false;      // KHR_materials_diffuse_transmission present
    float transparency = 0.3f;         // leaf transparency alpha (diffuseTransmissionFactor or default)
    float thickness = 0.5f;            // Eq. 6 s_i, optical thickness of the leaf
};

// One glTF primitive (or one procedural part), flattened to world space.
struct Primitive {
    std::string name;                  // "mesh name / primitive index" for messages
    int gltfMesh = -1, gltfPrimitive = -1;
    int gltfNode = -1;                 // node instancing this mesh (world transform applied)
    SurfaceClass surface = SurfaceClass::Receiver;
    int material = -1;                 // index into Scene::materials, -1 = default
    std::vector<glm::vec3> positions;  // world space
    std::vector<glm::vec3> normals;    // world space, normalised; may be empty
    std::vector<glm::vec2> texcoords;  // TEXCOORD_0; may be empty
    std::vector<glm::vec4> colors;     // COLOR_0 as loaded; may be empty
    std::vector<uint32_t> indices;     // triangle list
    // Foliage only: per vertex, the 1-based global leaf id (Scene::leaves[id - 1]).
    std::vector<uint32_t> leafIds;
    // Baked ambient (Eq. 3), per vertex, when the file had it or a bake filled it.
    std::vector<glm::vec3> ambientFront, ambientBack;
    std::vector<glm::vec2> visibility;  // raw visible pixel counts (front, back)
};

struct Leaf {
    uint32_t primitive = 0;            // index into Scene::primitives
    uint32_t firstTriangle = 0;        // lowest triangle index of the leaf within its primitive
    uint32_t triangleCount = 0;
    float transparency = 0.3f;         // from its material
};

struct Scene {
    std::string source;                // file path or "procedural(...)"
    std::vector<Primitive> primitives;
    std::vector<Material> materials;
    std::vector<Texture> textures;
    std::vector<Leaf> leaves;          // leaf id i+1 is leaves[i]
    std::vector<std::string> warnings; // non-fatal problems met while loading (missing textures, ...)

    bool hasFoliage() const { return !leaves.empty(); }
    bool hasReceivers() const;
    bool hasBakedAmbient() const;      // every foliage primitive has ambientFront/Back
    // Bounds of the positions; an empty set gives lo = hi = 0.
    void bounds(SurfaceClass surface, glm::vec3* lo, glm::vec3* hi) const;       // of one class
    void boundsAll(glm::vec3* lo, glm::vec3* hi) const;
};

// Splits every foliage primitive into leaves: connected components of triangles sharing a vertex
// index (or a welded position), or the values of `explicitLeafIds` per vertex when the primitive
// had a _LEAF_ID attribute (pass them in Primitive::leafIds before calling; 0-based or 1-based ids
// local to the primitive are renumbered globally). Fills Scene::leaves and Primitive::leafIds.
void splitLeaves(Scene& scene, bool primitivesHaveLeafIdAttribute = false);

// Name-pattern classification (case-insensitive substring match on material then mesh name).
struct ClassifyRules {
    std::vector<std::string> foliage{"leaf", "leaves", "foliage", "needle", "frond"};
    std::vector<std::string> occluder{"trunk", "bark", "branch", "stem", "wood", "twig"};
    // anything else is a receiver
};
SurfaceClass classify(const std::string& materialName, const std::string& meshName, const ClassifyRules& rules);

// ---- Canopy inputs built from a scene ----
// Owns the arrays a GeometryDesc / AlphaMaskDesc points into.
struct CanopyGeometry {
    std::vector<float> positions, texcoords, leafTransparency;
    std::vector<uint32_t> leafIds, maskLayers, indices;
    std::vector<uint8_t> maskAlpha;
    uint32_t maskWidth = 0, maskHeight = 0, maskLayersCount = 0;
    float maskCutoff = 0.5f;
    uint32_t leafCount = 0;
    // Where each primitive's vertices start in the packed arrays (for writing results back);
    // kNoMask (0xFFFFFFFF) for primitives not packed.
    std::vector<uint32_t> primitiveFirstVertex;

    GeometryDesc geometry() const;
    AlphaMaskDesc masks() const;
};
// includeOccluders: the bake set (foliage + trunk/branches); false: foliage only (light pass).
// Alpha masks of MASK/BLEND foliage materials are resampled to maskSize^2, one layer per texture.
CanopyGeometry buildCanopyGeometry(const Scene& scene, bool includeOccluders, uint32_t maskSize = 256);

// ---- procedural tree: the embedded default scene ----
// Primitives: "trunk" (Occluder: trunk + branches, closed tapered cylinders), "leaves" (Foliage:
// one quad per leaf, 4 vertices, triangles 2i and 2i+1 are leaf i+1), "ground" (Receiver, when
// `ground`). Leaf centres lie inside the crown ellipsoid centred at (0, 0.65 height, 0) with radii
// (crownRadius, crownHalfHeight, crownRadius), crownHalfHeight 0 meaning 0.35 height (the default
// tree's near-ball); corners within leafSize of it. Deterministic per seed.
struct ProceduralTreeParams {
    uint32_t seed = 1;
    uint32_t leafCount = 4000;         // 1 .. 1,000,000+
    float height = 6.f;                // metres, ground at y = 0, +Y up
    float crownRadius = 2.2f;
    float crownHalfHeight = 0.f;       // vertical half-axis of the crown; 0 = 0.35 height (flat / tall crowns)
    float leafSize = 0.18f;            // quad edge
    uint32_t branchCount = 9;
    bool ground = true;                // add a receiver ground plane
    float groundHalfSize = 8.f;
    float leafTransparency = 0.3f;
};
Scene makeProceduralTree(const ProceduralTreeParams& params = {});

}  // namespace canopy::scene
