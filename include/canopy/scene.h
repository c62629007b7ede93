// CPU scene model shared by the loaders (canopy::gltf), the procedural tree generator, the bake
// tools and the samples' renderer. Library canopy::scene (GLM only, no file formats).
#pragma once

#include <canopy/canopy.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace canopy::scene {

// The environment when none is given: the constant sky colour (linear RGB) that the samples'
// renderer lights with (RenderSettings::ambientColor) and that every bake uses for I = I' of Eq. 3
// (`canopy render`'s render-time bake and `canopy bake`), so a baked file renders like the scene it
// was baked from. Defined here, once.
inline constexpr glm::vec3 kDefaultAmbientColor{0.22f, 0.25f, 0.30f};

enum class SurfaceClass : uint8_t { Foliage, Occluder, Receiver };
const char* surfaceClassName(SurfaceClass c);

enum class AlphaMode : uint8_t { Opaque, Mask, Blend };

struct Texture {
    std::string name;      // URI or image name, for messages
    uint32_t width = 0, height = 0;
    std::vector<uint8_t> rgba;  // 8-bit RGBA, row 0 = top (glTF/PNG order)
};

// KHR_texture_transform on one texture reference; identity when the file has none.
struct TextureTransform {
    glm::vec2 offset{0.f}, scale{1.f};
    float rotation = 0.f;  // radians, as the extension defines it
    int texCoord = -1;     // the extension's texCoord override; -1 = none
    bool present = false;
    // uv' = matrix() * (u, v, 1): translation * rotation * scale, exactly the extension's definition.
    glm::mat3 matrix() const;
    glm::vec2 apply(glm::vec2 uv) const { return glm::vec2(matrix() * glm::vec3(uv, 1.f)); }
};

struct Material {
    std::string name;
    glm::vec4 baseColor{1.f};          // linear RGBA factor
    int baseColorTexture = -1;         // index into Scene::textures, -1 = none
    int baseColorTexCoord = 0;         // TEXCOORD_n set of the base colour (0 or 1)
    TextureTransform baseColorTransform;
    AlphaMode alphaMode = AlphaMode::Opaque;
    float alphaCutoff = 0.5f;
    bool doubleSided = false;
    bool hasTransmission = false;      // KHR_materials_diffuse_transmission present
    bool hasSpecularTransmission = false;  // KHR_materials_transmission present
    bool hasVolume = false;            // KHR_materials_volume present
    float transparency = 0.3f;         // leaf transparency alpha (diffuseTransmissionFactor or default)
    // diffuseTransmissionColorFactor (linear, [0, 1] per channel; white without): the physical leaf
    // transmits T = transparency x transmissionColor x base colour (docs/lighting.md, "The leaf").
    glm::vec3 transmissionColor{1.f};
    float thickness = 0.5f;            // Eq. 6 s_i, optical thickness of the leaf
    // Tangent-space normal map (glTF normalTexture; RGB = XYZ in [0,1], +Y up in uv space).
    int normalTexture = -1;            // index into Scene::textures, -1 = none
    int normalTexCoord = 0;
    float normalScale = 1.f;
    // Metallic-roughness (glTF pbrMetallicRoughness; the texture's B = metal, G = roughness).
    float metallic = 1.f, roughness = 1.f;
    int metallicRoughnessTexture = -1; // index into Scene::textures, -1 = none
    int metallicRoughnessTexCoord = 0;
};

// One glTF primitive (or one procedural part), flattened to world space. A glTF primitive drawn by
// several nodes, or by one node with EXT_mesh_gpu_instancing, is one Primitive per instance; the
// identity (mesh, primitive, node, instance) and the instance's transform are kept so that the
// instances can be regrouped. The exception is a primitive of an instance set (instanceSet >= 0):
// its arrays are in the OBJECT space of a tree asset drawn once per transform of
// Scene::instanceSets[instanceSet] (gltf::LoadOptions::keepInstances, makeProceduralForest).
struct Primitive {
    std::string name;                  // "mesh name / primitive index" for messages
    int gltfMesh = -1, gltfPrimitive = -1;
    int gltfNode = -1;                 // node instancing this mesh (world transform applied)
    int gltfInstance = -1;             // EXT_mesh_gpu_instancing instance of that node; -1 = the node itself
    glm::mat4 world{1.f};              // object -> world transform that was applied to the vertices
    SurfaceClass surface = SurfaceClass::Receiver;
    std::string classReason;           // the rule that decided `surface` (classifyScene); empty: set by the scene's maker
    int recordedClass = -1;            // class a baked file recorded (SurfaceClass value), -1 = none
    int material = -1;                 // index into Scene::materials, -1 = default
    std::vector<glm::vec3> positions;  // world space
    std::vector<glm::vec3> normals;    // world space, normalised; may be empty
    std::vector<glm::vec4> tangents;   // world space xyz (unit) + handedness w (+-1); with a normal map, else may be empty
    bool tangentsGenerated = false;    // tangents were made from the uvs (the file had no TANGENT)
    std::vector<glm::vec2> texcoords;  // TEXCOORD_0; may be empty
    std::vector<glm::vec2> texcoords1; // TEXCOORD_1; may be empty
    std::vector<glm::vec4> colors;     // COLOR_0 as loaded; may be empty
    // COLOR_0 is the display copy of the front ambient that Canopy's bake wrote (gltf.h saveScene: an
    // accessor with extras.canopy, or an older file's COLOR_0 beside _CANOPY_AO_BACK), not a vertex
    // colour: no albedo (vertexColorsOf).
    bool colorsFromBake = false;
    std::vector<uint32_t> indices;     // triangle list
    // Foliage only: per vertex, the 1-based global leaf id (Scene::leaves[id - 1]).
    std::vector<uint32_t> leafIds;
    // Baked ambient (Eq. 3), per vertex, when the file had it or a bake filled it.
    std::vector<glm::vec3> ambientFront, ambientBack;
    std::vector<glm::vec2> visibility;  // raw visible pixel counts (front, back)
    // >= 0: part of an instanced tree asset (positions, normals and tangents in object space; world =
    // identity); -1: world space, drawn once. Leaves of instanced primitives are the asset's leaves,
    // listed once in Scene::leaves and shared by every instance.
    int instanceSet = -1;
};

// One tree asset's placements: the primitives with Primitive::instanceSet == its index are drawn
// once per transform (object -> world; mirrors, flattening and huge scales are allowed).
struct InstanceSet {
    std::string name;
    std::vector<glm::mat4> transforms;
};

struct Leaf {
    uint32_t primitive = 0;            // index into Scene::primitives
    uint32_t firstTriangle = 0;        // lowest triangle index of the leaf within its primitive
    uint32_t triangleCount = 0;
    float transparency = 0.3f;         // from its material
};

struct LeafLightNetwork;   // canopy/leaf_neighbours.h

// What the leaf-to-leaf light of the last bake found (SceneBakeSettings::leafBounce), for the
// renderer's crown_bounce (docs/lighting.md): set by a bake with it of a scene baked as one set.
struct LeafBounceRecord {
    bool valid = false;
    glm::vec3 sky{0.f};       // the sky I the bake lit with (an environment's mean)
    glm::vec3 radiance{0.f};  // canopy::LeafBounceField::radiance
    glm::vec3 gain{0.f};      // canopy::LeafBounceField::gain
    // With SceneBakeSettings::leafNeighbourRays: the sides' neighbour lists and lobes, for the sun's
    // per-side scattered light (canopy::scene::neighbourSun); null without.
    std::shared_ptr<const LeafLightNetwork> network;
};

struct Scene {
    std::string source;                // file path or "procedural(...)"
    std::vector<Primitive> primitives;
    std::vector<Material> materials;
    std::vector<Texture> textures;
    std::vector<Leaf> leaves;          // leaf id i+1 is leaves[i]
    std::vector<std::string> warnings; // non-fatal problems met while loading (missing textures, ...)
    // Settings a baked file recorded (name -> JSON value text), e.g. {"resolution", "256"}; empty otherwise.
    std::vector<std::pair<std::string, std::string>> bakeSettings;
    // Tree assets drawn many times (Primitive::instanceSet); empty for a flattened scene.
    std::vector<InstanceSet> instanceSets;
    LeafBounceRecord leafBounce;       // not saved to files

    bool hasFoliage() const { return !leaves.empty(); }
    bool hasReceivers() const;
    bool hasBakedAmbient() const;      // every foliage primitive has ambientFront/Back
    // Bounds of the positions (in world space: instanced primitives through their transforms); an
    // empty set gives lo = hi = 0.
    void bounds(SurfaceClass surface, glm::vec3* lo, glm::vec3* hi) const;       // of one class
    void boundsAll(glm::vec3* lo, glm::vec3* hi) const;
    // How many times the primitive is drawn: its set's transform count, or 1.
    size_t instanceCount(const Primitive& primitive) const;
};

// ---- instancing (issue 13) ----
// The object -> world transform applied to a primitive's arrays: positions by `m`, normals by its
// inverse transpose, tangents by `m` (handedness flipped by a mirror), the winding swapped by a mirror
// so counter-clockwise stays the front. Zero-scale transforms keep finite arrays (normals fall back
// to the untransformed direction).
void transformPrimitive(Primitive& primitive, const glm::dmat4& m);
// The scene with every instance set flattened into world-space primitives, one per instance, each
// with its own leaves (ids renumbered); what a loader gave before instances were kept.
Scene expandInstances(const Scene& scene);
// The uvs the material's base colour (and its alpha mask) is sampled at, per vertex: the set the
// material names (TEXCOORD_0 or _1) with its KHR_texture_transform applied. Empty when the primitive
// has no such set of the vertex count. Every consumer of the base colour (the renderer's shading,
// the light pass's and the bake's alpha masks, the classifier) reads these, so they all cut a leaf
// where the others do.
std::vector<glm::vec2> baseColorTexcoords(const Scene& scene, const Primitive& primitive);

// The primitive's vertex colours as glTF's COLOR_0 defines them, a linear RGBA factor on the base colour
// (the albedo and the alpha): its colors, or null when it has none per vertex or they are the bake's
// display copy (Primitive::colorsFromBake).
inline const std::vector<glm::vec4>* vertexColorsOf(const Primitive& primitive) {
    return !primitive.colorsFromBake && !primitive.colors.empty() && primitive.colors.size() == primitive.positions.size()
               ? &primitive.colors
               : nullptr;
}

// Per-vertex tangents from the uvs (per-triangle uv derivatives accumulated per vertex, then
// Gram-Schmidt against the normal; w = handedness): for normal-mapped primitives without TANGENT.
// Needs normals and texcoords of the vertex count (uses texcoords1 when `texCoord` is 1); leaves
// `tangents` empty otherwise. Not MikkTSpace: shared vertices get the average of their triangles.
void generateTangents(Primitive& primitive, int texCoord = 0);

// Splits every foliage primitive into leaves: connected components of triangles sharing a vertex
// index (or a welded position), or the values of `explicitLeafIds` per vertex when the primitive
// had a _LEAF_ID attribute (pass them in Primitive::leafIds before calling; 0-based or 1-based ids
// local to the primitive are renumbered globally). Fills Scene::leaves and Primitive::leafIds.
void splitLeaves(Scene& scene, bool primitivesHaveLeafIdAttribute = false);

// ---- classification: foliage / occluder / receiver ----
// What decides, first match wins (module/scene/classify.cpp; docs/assets.md):
//   1. an override (the runner's --foliage / --occluder / --receiver NAME): a case-insensitive
//      substring of the mesh or material name;
//   2. the class a baked file recorded (Primitive::recordedClass);
//   3. foliage from what the file says: KHR_materials_diffuse_transmission; alpha MASK/BLEND whose
//      base-colour alpha cuts away part of the surface the uvs cover; KHR_materials_transmission /
//      KHR_materials_volume; many small disconnected open parts (cards);
//   4. foliage from the name hints;
//   then, for the rest (needs the foliage found above):
//   5. receiver: a flat surface, or one far wider than the foliage, below the foliage;
//   6. occluder: an opaque closed mesh touching the foliage;
//   7. occluder / receiver from the name hints;
//   8. receiver: everything else.
// Instances of one glTF primitive share one decision.
struct ClassifyRules {
    // Name hints (case-insensitive substrings of the material, then the mesh name).
    std::vector<std::string> foliage{"leaf", "leaves", "foliage", "needle", "frond"};
    std::vector<std::string> occluder{"trunk", "bark", "branch", "stem", "wood", "twig"};
    std::vector<std::string> receiver{"ground", "terrain", "floor", "soil"};
    // Overrides: (name substring, class), first match wins, before anything the file says.
    std::vector<std::pair<std::string, SurfaceClass>> overrides;

    // The runner's flags: --receiver, --foliage, --occluder names, in that order of precedence.
    void addOverrides(const std::vector<std::string>& foliageNames, const std::vector<std::string>& occluderNames,
                      const std::vector<std::string>& receiverNames);
};
// The name hints alone (rule 4 and 7 above): foliage patterns win over occluder patterns within one
// name, the material name is asked before the mesh name; no match is a receiver.
SurfaceClass classify(const std::string& materialName, const std::string& meshName, const ClassifyRules& rules);
// Sets every primitive's surface and classReason by the rules above. Call splitLeaves afterwards.
void classifyScene(Scene& scene, const ClassifyRules& rules);

// One row per glTF primitive (its instances together) or per procedural part.
struct ClassificationRow {
    std::string mesh, material;
    size_t triangles = 0;              // of one instance
    size_t instances = 0;
    SurfaceClass surface = SurfaceClass::Receiver;
    std::string reason;
};
std::vector<ClassificationRow> classificationTable(const Scene& scene);
// The table as text, one line per row, each line starting with `prefix` (e.g. "canopy render: ").
std::string formatClassificationTable(const Scene& scene, const std::string& prefix);
// Why a scene without foliage was refused: the mesh and material names seen and the flag that would
// fix it (--foliage NAME naming the most card-like part). One paragraph, no trailing newline.
std::string noFoliageMessage(const Scene& scene);

// ---- Canopy inputs built from a scene ----
// Owns the arrays a GeometryDesc / AlphaMaskDesc points into.
struct CanopyGeometry {
    std::vector<float> positions, texcoords, leafTransparency;
    std::vector<float> wind;   // 8 floats per vertex (WindVertex) when attachWind filled it (canopy/scene_wind.h)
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

// ---- procedural forest: the embedded forest (`canopy render --forest K`) ----
// `assets` distinct procedural trees (seeds seed, seed + 1, ...; leaf counts and heights varied
// around `tree`), each one instance set, placed on a jittered square grid `spacing` apart around the
// origin (K = treeCount cells nearest the centre), each with its own yaw (0..2 pi) and uniform scale
// (minScale..maxScale); the first `assets` trees take one asset each, the rest one at random; one
// ground (receiver) under the whole forest. Deterministic per seed.
struct ProceduralForestParams {
    uint32_t treeCount = 16;
    uint32_t assets = 3;
    float spacing = 6.f;          // metres between grid cells
    float jitter = 0.3f;          // fraction of the spacing a tree moves off its cell centre
    float minScale = 0.8f, maxScale = 1.2f;
    uint32_t seed = 1;
    ProceduralTreeParams tree;    // the first asset (leaf count, sizes); `ground` ignored
    bool ground = true;
};
Scene makeProceduralForest(const ProceduralForestParams& params = {});

}  // namespace canopy::scene
