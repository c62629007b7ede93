// The frame plan: which features this scene and these settings need, and why (docs/features.md).
// Decided once when the renderer is created; every other part creates only what the plan enables
// (pipelines, maps, Canopy objects, vertex attributes). The plan also explains itself: a list of
// features, each on or off with the reason, which the renderer's FeatureReport (and `canopy render
// --features-json`) carries together with the resources and pipelines actually created.
#pragma once

#include <canopy/scene.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "render_settings.h"
#include "scene_geometry.h"

namespace canopy::render {

struct FeatureDecision {
    std::string name;
    bool enabled = false;
    std::string reason;
};
struct ResourceUse {
    std::string name;     // "renderer.*" or "canopy.light_pass.*"
    uint64_t bytes = 0;   // device memory (vkGet*MemoryRequirements / canopy::MemoryReport)
};
struct PipelineUse {
    std::string name;
    std::vector<std::pair<std::string, int>> specConstants;
};
struct FeatureReport {
    std::vector<FeatureDecision> features;
    std::vector<ResourceUse> resources;
    std::vector<PipelineUse> pipelines;
    bool canopyContext = false;     // a canopy::Context was created by the renderer
    uint64_t lightPassRasters = 0;  // canopy::lightPassRasterCount after the last frame
    // "lod": the level-of-detail settings and the last frame's leaf counts, as JSON values by name.
    std::vector<std::pair<std::string, std::string>> lod;
    // The first light's map layers after the last frame (a sun's cascades; one entry for a fitted
    // map): world -> light clip (column-major), the view distance each reaches (0 without a camera)
    // and its texel in world units.
    struct MapLayer {
        float worldToLight[16] = {};
        float splitDistance = 0.f, texelSize = 0.f;
    };
    std::vector<MapLayer> firstLightLayers;
    const FeatureDecision* find(const std::string& name) const;
    bool hasPipeline(const std::string& name) const;
    uint64_t totalBytes() const;
};
// {"features": {NAME: {"enabled": .., "reason": ..}}, "resources": [{"name", "bytes"}], "pipelines": [..]}
std::string featuresJson(const FeatureReport& report);

// What the light stage turned out to be, known only after it was created and frames were rendered.
struct LightPassOutcome {
    bool created = false;
    bool countWeighting = false;  // canopy::lightPassFeatures: the opacity-weighted count was compiled in
    uint64_t rasters = 0;         // canopy::lightPassRasterCount
    uint64_t frames = 0;          // frames rendered so far
    LightMapEncoding encoding = LightMapEncoding::Rgba32f;  // the light maps' encoding (after any fallback)
    std::string encodingFallback;  // why the default stencil encoding fell back to Rgba32f (empty: it did not)
    std::vector<FeatureReport::MapLayer> firstLightLayers;  // FeatureReport::firstLightLayers
};

struct FramePlan {
    bool canopyLighting = false;
    bool directTerm = false;        // the direct term is shown (terms direct/complete)
    bool leafDraws = false, surfaceDraws = false;
    bool translucentLeaves = false; // some leaf has transparency > 0
    bool canopyFoliage = false;     // Canopy lighting and foliage to light
    bool lightPass = false;         // self_shadowing: the Canopy light pass builds a light map
    bool bakedAmbient = false;      // 56-byte (or 80-byte) vertices carrying Eq. 3's ambient
    bool onePipeline = false;       // one main pipeline with every surface path (baseline, forceAllPaths)
    bool depthPass = false;         // the depth shadow map is rendered (baseline; Canopy with occluderShadows)
    uint32_t vertexStride = kUnbakedVertexStride;
    uint32_t lightCount = 1;        // lights shaded (RenderSettings::lights or its shorthand)
    bool spotLights = false, pointLights = false;  // some light is a spot / point light (their code is compiled in)
    // Light-map and depth-map cascades: 1 = one map fitted to the scene (a single tree), 2..4 =
    // camera-following cascades (a forest: the scene has instance sets); RenderSettings::cascades forces it.
    uint32_t cascades = 1;
    bool wind = false;              // RenderSettings::wind with a tree to pose: wind weights on the GPU, kWind pipelines
    bool normalMaps = false;        // some draw has a tangent-space normal map: 80-byte vertices, kNormalMaps pipelines
    bool vertexColors = false;      // some draw has COLOR_0 (Draw::vertexColors): 88-byte vertices, kVertexColors pipelines
    // The light maps are a stencil encoding (RenderSettings::lightMapEncoding, as the light stage made
    // them): stencil_counts pipelines, which read each light's count image (kBindingLightCounts).
    bool stencilCounts = false;
    // RenderSettings::temporalV with Canopy lighting and a direct term: the V history attachments and
    // the temporal_v pipelines (docs/lights.md, "The moving sun").
    bool temporalV = false;
    // The leaf (RenderSettings::leafModel, docs/lighting.md "The leaf"): Canopy lighting with the
    // physical leaf; some leaf transmits (t > 0; else leaf_transmission = 0 compiles the transmitted
    // terms out); and its scattered-light terms, each compiled in only where the scene has what it lights.
    bool physicalLeaf = false;
    bool leafTransmission = true;
    bool crownScatter = false;       // leaves under the light map's count (a light pass, leaves drawn)
    bool crownTransmission = false;  // receivers under the crown (a light pass, receivers, t > 0)
    bool skyOcclusion = false;       // receivers' sky hidden by one world-space crown (ambient shown)
    bool crownNeighbours = false;    // leaves get the sun their lit neighbours scatter (a leaf-bounce bake, one crown)
    bool neighbourSunLists = false;  // ... per leaf side over the bake's neighbour lists (crown_neighbours = 2)
    // Light 0 (a sun over a forest's cascades) shades each tree's own shadow from its asset's
    // self-shadow maps (RenderSettings::selfShadowMaps; glsl/scene_self_shadow.glsl).
    bool selfMaps = false;
    bool instancedAssets = false;    // the scene has instance sets (a forest): no one crown sphere
    // Level of detail (RenderSettings::lod): the tree assets drawn with it (their instance sets have
    // their foliage in one primitive), and the sets left at full detail (foliage over several).
    bool lod = false;
    uint32_t lodAssets = 0, lodSetsAtFullDetail = 0;

    // Every feature in the report's order with its reason; `outcome` supplies what only the created
    // light stage knows (its variant, its raster count).
    std::vector<FeatureDecision> features(const RenderSettings& settings, const LightPassOutcome& outcome) const;
};

FramePlan planFrame(const scene::Scene& scene, const PackedScene& packed, const RenderSettings& settings);

}  // namespace canopy::render
