// The CPU side of a scene as the renderer draws it: one interleaved vertex stream, one index
// stream and one draw per primitive (its push constants, texture and class), the instance records
// (the identity, then every instance set's transforms), plus the bounds the cameras and the light
// fit need. An instanced tree asset's primitives are packed once, in object space, and drawn
// instanced; the bytes do not grow with the instance count (only the 48-byte records do). Built
// once per scene; checked here (bad indices, non-finite positions or transforms) so that nothing
// later can read out of range.
#pragma once

#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "render_settings.h"
#include "shader_interface.h"

namespace canopy::render {

struct Bounds {
    glm::vec3 lo{INFINITY}, hi{-INFINITY};
    bool empty() const { return !(lo.x <= hi.x); }
    void add(const glm::vec3& p) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
};

struct Draw {
    uint32_t firstIndex = 0, indexCount = 0;
    int32_t vertexOffset = 0;
    uint32_t firstInstance = 0, instanceCount = 1;  // records in PackedScene::instances (0 = the identity)
    Bounds objectBounds;                            // of the vertices as stored (object space when instanced)
    int texture = -1;        // base colour: scene texture index, -1 = none
    int normalTexture = -1;  // tangent-space normal map: scene texture index, -1 = none
    uint32_t primitive = 0;  // the scene primitive drawn (Scene::primitives index)
    DrawPush push{};
    scene::SurfaceClass surface = scene::SurfaceClass::Receiver;
    bool caster = false;  // drawn into the depth shadow map
    bool vertexColors = false;  // the primitive's COLOR_0 is in its vertices (scene::vertexColorsOf; else white)
    bool isLeaf() const { return surface == scene::SurfaceClass::Foliage; }
};

struct SceneCounts {
    size_t primitives = 0, triangles = 0, foliageTriangles = 0, leaves = 0, textures = 0;  // stored once
    size_t instanceSets = 0, instances = 0;  // tree assets drawn instanced, and their instances
    size_t drawnTriangles = 0;               // triangles over every instance, at full detail
    // Level of detail (SceneRenderer::counts, after a frame): the leaves of the LOD assets over every
    // instance at full detail, and those the last frame's shading pass drew. 0 and 0 without LOD.
    size_t lodFullDetailLeaves = 0, lodShadingLeaves = 0;
    size_t impostors = 0;  // trees the last frame drew as impostors (the far tier; in the blend band too)
    size_t farLightCulled = 0;  // far-tier trees the last frame left out of the light pass (RenderSettings::impostorLightCull)
    size_t farLightTiled = 0;   // far-tier trees the last frame cast through their tiles' draws (RenderSettings::farCasterTiles)
    // Light 0's pass, per layer of the last frame: how far it reaches (m; 0 without a camera) and the
    // instances it drew after culling (LightCascade::splitDistance, instancesDrawn).
    std::vector<float> lightLayerReach;
    std::vector<uint32_t> lightLayerInstances;
    size_t mainPassInstances = 0;  // LOD: the instanced draws' instances the last frame's main pass drew (in view)
};

struct PackedScene {
    std::vector<Vertex> vertices;
    std::vector<uint32_t> indices;
    std::vector<Draw> draws;
    // The instance records, [0] = the identity, then each set's (setFirstInstance): never held here.
    // SceneResources writes them from the scene straight into the instance buffer (writeInstanceRecords)
    // and points `instances` at its mapped copy, so a forest's records exist once (docs/forest.md,
    // "glTF forests", memory); null until then.
    const InstanceRecord* instances = nullptr;
    size_t instanceRecordCount = 0;
    std::vector<uint32_t> setFirstInstance;
    std::vector<int> usedTextures;  // scene texture indices some draw samples as base colour, in first-use order
    std::vector<int> usedNormalTextures;  // ... as a normal map (the same image may be in both: its own upload)
    Bounds casters, all;
    SceneCounts counts;
};

// `canopyLighting` decides which draws cast into the depth shadow map: every non-receiver in the
// baseline, the occluders only under Canopy lighting (foliage shadows come from the light map).
// False with `error` naming the primitive (or the instance) when the scene is malformed or has no triangle.
bool packScene(const scene::Scene& scene, bool canopyLighting, LeafModel leafModel, PackedScene* packed, std::string* error);

// The physical leaf's diffuse transmittance factor per channel (T = factor x C): the material's t
// (diffuseTransmissionFactor, or the default/--leaf-transparency) times its
// diffuseTransmissionColorFactor; materialless foliage: the default 0.3.
glm::vec3 leafTransmissionFactor(const scene::Material* material);

// The scene's representative leaf (FrameUniforms::crownLayer: R = C, T = t C): rgb the mean base colour factor of the
// leaves' materials, w their mean t, over the leaves; zero without leaves.
glm::vec4 sceneLeafLayer(const scene::Scene& scene);

// The crown as the receivers' sky sees it (FrameUniforms::crownSphere, sky_occlusion): xyz the centre
// of the foliage's box, w the mean of its half extents, and the mean number of leaves a ray through
// that sphere meets (the leaves' one-sided area over 2, their mean projection, over the sphere's cross
// section). A zero sphere without world-space foliage (instanced assets: a forest is no one sphere).
glm::vec4 crownSphereOf(const scene::Scene& scene, float* meanLeavesOnRay);

// A forest's crown (instanced assets): w the radius of the instance sets' crowns (each set's foliage box
// in object space, as crownSphereOf, times its instances' mean linear scale; the instance-weighted mean),
// xyz 0 (each receiver finds the crown that shadows it: scene_main.frag, receiverCrownSphere), and their
// mean leaves on a ray. Zero without instanced foliage. The scales come from the packed scene's
// instance records (`packed.instances` set), not the scene's transforms, which may be released by then.
glm::vec4 instancedCrownOf(const scene::Scene& scene, const PackedScene& packed, float* meanLeavesOnRay);

// The record of an object -> world transform (rows, and the normals' rows: the signed cofactor).
InstanceRecord instanceRecord(const glm::mat4& objectToWorld);
// PackedScene::instanceRecordCount records into `out`: the identity, then every set's transforms.
void writeInstanceRecords(const scene::Scene& scene, InstanceRecord* out);
// The object -> world transform a record holds (its rows; the last row 0 0 0 1).
glm::mat4 recordTransform(const InstanceRecord& record);
// Instance set `set`'s instances in the packed scene (its records from setFirstInstance[set] on).
uint32_t setInstanceCount(const PackedScene& packed, size_t set);

}  // namespace canopy::render
