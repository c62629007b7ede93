// What a SceneRenderer is created with: the lighting method, the terms shown, the map sizes and the
// switches of the feature plan (docs/features.md). Fixed for the renderer's life: pipelines are
// specialised on them. What may change every frame is in FrameParams (scene_renderer.h).
#pragma once

#include <canopy/canopy.h>
#include <canopy/lod.h>
#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <algorithm>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "scene_lights.h"

namespace canopy::render {

enum class Lighting { Baseline, Canopy };
// Which terms are lit (paper Fig. 3 panels): none = albedo only (unlit), ambient only, direct
// only, or both.
enum class Terms { None, Ambient, Direct, Complete };
// The values are scene_main.frag's kModel specialization constant.
enum class Model { Paper = 0, Transmittance = 1, Stepped = 2 };
// How directional light maps are read (docs/lights.md, "The moving sun"): the paper's one nearest
// texel, or the model evaluated on the 2x2 texels around the point and blended bilinearly, or on 4x4
// texels with cubic B-spline weights (canopy_lights.glsl). The values are kLightFilter.
enum class LightLookup { Nearest = 0, Filtered = 1, Smooth = 2 };
// The leaf every term derives from (docs/lighting.md, "The leaf"): the paper's (Eq. 6's lit side
// (1 + e^{-2s}) C and unlit e^{-2s} C, the light map passing the leaf transparency alpha straight) or
// the physical thin leaf (reflectance C, diffuse transmittance t C, only the alpha mask's holes straight).
// The values are scene_main.frag's kLeafModel.
enum class LeafModel { Paper = 0, Physical = 1 };
const char* leafModelName(LeafModel);
bool leafModelFromName(const std::string& name, LeafModel* out);

// The renderer's light-map encoding (RenderSettings::lightMapEncoding unset): R16G16_UNORM depths and
// the stencil count, the fastest light pass with no error added for one leaf transparency and less
// than the map's own with mixed ones (docs/lighting.md, "Encodings"). Rgba32f stays selectable, and is
// what the renderer falls back to where the device samples no stencil format.
inline constexpr LightMapEncoding kDefaultLightMapEncoding = LightMapEncoding::Rg16UnormStencil;
// `canopy render --light-map-encoding` names: rgba32f, rgba16f, unorm16, stencil, stencil16.
const char* lightMapEncodingName(LightMapEncoding);
bool lightMapEncodingFromName(const std::string& name, LightMapEncoding* out);
inline bool isStencilEncoding(LightMapEncoding e) {
    return e == LightMapEncoding::Rg32fStencil || e == LightMapEncoding::Rg16UnormStencil;
}

const char* lightingName(Lighting);
const char* termsName(Terms);
const char* modelName(Model);

struct RenderSettings {
    uint32_t width = 640, height = 480;
    // Unset = defaultCamera(): framing the scene bounds from a 3/4 view, +Y up.
    std::optional<glm::vec3> cameraPosition, cameraTarget;
    float fovYDegrees = 40.f;
    glm::vec3 lightDirection{-0.45f, -1.0f, -0.35f};  // direction the light travels
    glm::vec3 lightColor{1.0f, 0.96f, 0.9f};
    // The lights (scene_lights.h), at most kMaxSceneLights. Empty: one directional light along
    // lightDirection with lightColor (the shorthand). Their number and kinds are fixed for the
    // renderer's life (a Canopy pass and map each); where they are may change every frame
    // (FrameParams::lights). Baseline lighting renders one directional light.
    std::vector<SceneLight> lights;
    glm::vec3 ambientColor = scene::kDefaultAmbientColor;  // constant ambient (sky): also every bake's default I
    glm::vec3 background{0.55f, 0.70f, 0.90f};         // linear sky colour
    // The product's defaults: Canopy lighting with the stepped model (the baseline stays
    // selectable: it is what Canopy is measured against).
    Lighting lighting = Lighting::Canopy;
    Terms terms = Terms::Complete;
    Model model = Model::Stepped;
    LightLookup lightLookup = LightLookup::Nearest;
    // The physical leaf by default: what an engine's material (glTF base colour, alpha mask,
    // KHR_materials_diffuse_transmission) describes; the paper's leaf stays selectable.
    LeafModel leafModel = LeafModel::Physical;
    // The physical leaf's terms for the light the crown scatters (docs/lighting.md, "The light the
    // leaves scatter"), each a specialization constant: the leaves' multiple scattering from the light
    // map's counts (crown_scatter), the sun's light transmitted diffusely through the crown onto the
    // receivers (crown_transmission), the sky the crown hides from the receivers (sky_occlusion).
    bool crownScatter = true;
    bool crownTransmission = true;
    bool skyOcclusion = true;
    // The physical leaf's leaf-to-leaf light in the render-time bake (SceneBakeSettings::leafBounce):
    // no cost at run time, the baked ambient changes. A file that brings its own bake keeps it.
    bool leafBounce = true;
    // With leafBounce: each leaf side's leaf light from the leaves it sees (SceneBakeSettings::
    // leafNeighbourRays, kLeafNeighbourRays rays per side) instead of the crown's mean field; the bake
    // only (the tools' crown term `lists`).
    bool leafNeighbours = true;
    // The sun's light that the lit leaves beside a leaf scatter to it (crown_neighbours): the bake's
    // mean field with the crown's first-scatter sun, a per-frame constant (needs leafBounce's bake).
    bool crownNeighbours = true;
    // Canopy lighting over a sequence of frames (renderFrame after renderFrame): V of every light is
    // blended with its own history, reprojected from the last frame (docs/lights.md, "The moving
    // sun": temporal reprojection), before the BRDF and the AOV use it. A history texel is used only
    // where it holds the same surface point (within temporalRejectPixels pixel footprints at the
    // point's distance) and lies on screen; elsewhere, and on the first frame, V alone. Off by default:
    // `canopy render` makes one frame, and a frame sequence is the host's to declare.
    bool temporalV = false;
    // The weight of this frame's V in the blend, (0, 1]. 0.15: the default view's flicker 1.34x the
    // exact's (goal 1.5) for a foliage MAE of 0.039 instead of 0.032 (the history lags the sun); 0.2
    // gives 1.51x and 0.037, 0.1 1.12x and 0.043 (docs/lights.md, "The moving sun").
    float temporalAlpha = 0.15f;
    // The rejection tolerance, in pixel footprints at the point's distance. A fixed camera finds the
    // very point again; a moving one only neighbours, a light-map texel or two away, whose V blended
    // in lifts the shadowed leaves (at 0.5 degrees of orbit a frame: foliage MAE 0.044 at 0.25, 0.057
    // at 2, 0.034 at 0.1, against 0.032 without temporal V).
    float temporalRejectPixels = 0.1f;
    uint32_t shadowMapSize = 2048;
    bool pcf = true;
    uint32_t lightMapSize = 1024;   // Canopy mode: per cascade layer
    // Canopy mode, a forest under a sun (docs/forest.md "Self-shadow maps"): each tree's own shadow from
    // its asset's maps, selfShadowBuckets azimuth buckets of selfShadowMapSize^2 (InstancedLightPassDesc),
    // the other trees' from the cascades. Applies to light 0 when it is directional and there are cascades.
    // Off by default: the main pass x1.3-1.5 on lavapipe, 168 MB per asset at 128 x 512^2, and with LOD on
    // the maps leave the far rings' mean V 0.09 too light (docs/forest.md "Self-shadow maps"). 128
    // buckets: the nearest bucket is the light turned by up to 1.4 degrees; 64 read 0.005-0.008 more
    // MAE in canopy_forest_rings' rings (docs/lod.md "V by distance with LOD").
    bool selfShadowMaps = false;
    uint32_t selfShadowBuckets = 128;
    uint32_t selfShadowMapSize = 512;
    // The tree's own term from the two buckets whose azimuths bracket the light, blended by the angle
    // (false: the nearest bucket alone, the light turned by up to pi / buckets; docs/lod.md "V by
    // distance with LOD" measures both). Two fetches and two terms a fragment instead of one.
    bool selfShadowBlend = false;
    // Canopy mode: how the light maps store Zn, Zf and the count (canopy::LightMapEncoding,
    // docs/lighting.md "Encodings"). Unset: kDefaultLightMapEncoding, falling back to Rgba32f (said in
    // the features report) where the device samples no stencil format; set: that encoding or a refusal.
    std::optional<LightMapEncoding> lightMapEncoding;
    // Light map and depth map cascades (docs/forest.md): 0 = automatic, one map fitted to the scene
    // for a scene without instance sets (a single tree), 3 camera-following cascades for a forest;
    // 1..4 forces the count (1 = the fitted map).
    uint32_t cascades = 0;
    // How far the cascades reach from the camera (world units); 0 = the camera's far plane.
    float shadowDistance = 0.f;
    // Where the cascades before the last end (canopy::CascadeCamera::innerCascadesReach, the light
    // map's and the depth map's alike). Below 0 (default): from the view, with the far tier the
    // distance beyond which every LOD tree's full-detail leaf is below a pixel
    // (SceneRenderer::innerCascadesReach), whatever the forest's size;
    // without the far tier none, as before (every split follows the shadow distance). 0: none.
    // Above 0: that distance (none where it is not inside (near, shadow distance)).
    float innerCascadesReach = -1.f;
    bool captureLightMap = false;   // Canopy mode: read the light map back into RenderedImage::lightMap
    // Canopy mode: also render the occluders-only depth map so the trunk/branches cast sharp
    // shadows (on the ground and on themselves). Off by default (decision, see canopy_bench_frame):
    // the trunk and ground are receivers lit by the light map's partial estimate (paper sect. 3.3),
    // which is the paper's method; the extra depth pass and, above all, the extra tap per fragment
    // cost ~30% of a frame on lavapipe while only adding the trunk's own thin shadow.
    bool occluderShadows = false;
    // renderScene(): after the image, render the same frame this many more times, each in its own
    // submission with GPU timestamps, into RenderStats::frameTimings (benchmarks; 0 = none).
    uint32_t timedFrames = 0;
    // Static light and foliage: the light map is rasterised once and reused by later frames
    // (canopy::recordLightPass skips the raster). Off by default so benchmarks time a moving light.
    bool reuseLightMap = false;
    // Tests/comparisons: one pipeline carrying every surface path and the light pass's count
    // weighting, whatever the scene needs (the pre-feature-plan renderer). See docs/features.md.
    bool forceAllPaths = false;
    // Per-pixel AOVs (world position + class, shading normal, V per light): extra colour attachments
    // of the main pass, read back with the colour into RenderedImage::aov (`canopy render --aov`).
    bool aovs = false;
    // Foliage that moves (docs/wind.md): the tree's wind weights (canopy::scene::computeWindWeights) go
    // to the GPU, and the main pass (scene_main.vert) and Canopy's light pass both pose the vertices
    // with glsl/canopy_wind.glsl at FrameParams::wind. Off: no wind data, no wind code.
    bool wind = false;
    WindDesc windDesc{};  // the wind frameFromSettings gives the frame (canopy render --wind/--time)
    // Foliage level of detail for the tree assets drawn instanced (docs/lod.md, lod_stage.h): each
    // instance's leaves fall with its projected leaf size (lodSettings), in the light pass and in
    // shading alike. Off: every leaf of every instance, as without LOD.
    bool lod = false;
    scene::LodSettings lodSettings;
    // With lod: the light pass draws every leaf (shading alone drops leaves: the light map keeps
    // which leaf lies on which light ray, the light pass keeps its full cost; docs/lod.md).
    bool lodLightFullDetail = false;
    // With lod, the far tier (impostor_stage.h, docs/lod.md "The far tier"): a tree whose crown projects
    // below impostorPixels pixels across is drawn as its asset's impostor (atlas cells of impostorCell^2
    // texels), dithered over a band up to 1.5x that size. 0 pixels: never.
    bool impostors = false;
    float impostorPixels = 12.f;
    uint32_t impostorCell = 32;
    // The far tier's light buckets: the atlas keeps the full tree's V for this many azimuths of light 0
    // in the asset's frame (ImpostorLayout::buckets), each 6 bytes a texel (its V half and scattered-sun
    // word) and one atlas frame per view to bake; docs/lod.md "V by distance with LOD" measures 8 to 64.
    uint32_t impostorLightBuckets = 8;
    // With impostors, the far tier's density shadow: a tree drawn as its impostor only is in the light
    // map as the first impostorLightLeaves leaves of its leaf order, grown and weighted to carry the
    // whole crown's count (canopy/lod.h's lodLevel), at most its coarsest LOD level's; 0: its LOD level.
    // 16: fewer leaves darken the ground under far trees (test_impostor ImpostorShadow: the light the
    // ground loses +23 % of the exact's at 16 leaves, as the leaves' own path; +73 % at 4, +136 % at 1).
    uint32_t impostorLightLeaves = 16;
    // With impostors and cascades, from the second frame on (last frame's layers): the far caster
    // culling (lod_stage.h FarCasterView: a tree drawn as its impostor alone is left out of the light
    // pass where its light column misses the camera's view, so it shades nothing there), and a tree
    // whose crown lies inside a finer layer's window at the coarsest level in the coarser layers
    // (shading reads the finer one there; LodDraws::build). Off: every tree casts at its shading level
    // in every layer.
    bool impostorLightCull = true;
    // With impostors, impostorLightLeaves > 0 and cascades, the far casters merged (far_caster_tiles.h): the trees
    // of one asset in one cell of a ground grid holding about farCasterTiles of them are kept as one
    // world-space mesh of their far light leaves, drawn as one instance in the light pass when every
    // one of them is drawn as its impostor alone (the same leaves as their own instances). 0: off.
    uint32_t farCasterTiles = 64;
};

// Whether a render-time bake for these settings adds the leaf-to-leaf light (SceneBakeSettings::leafBounce).
bool bakesLeafBounce(const RenderSettings& settings);
// The rays per leaf side of its render-time bake's neighbour lists (SceneBakeSettings::leafNeighbourRays):
// kLeafNeighbourRays with leafBounce and leafNeighbours, else 0 (the mean field).
inline constexpr uint32_t kLeafNeighbourRays = 64;
uint32_t bakesLeafNeighbourRays(const RenderSettings& settings);

// The lights a renderer made with `settings` shades: RenderSettings::lights, or the shorthand (one
// directional light along lightDirection with lightColor).
inline std::vector<SceneLight> createdLights(const RenderSettings& settings) {
    if (!settings.lights.empty()) return settings.lights;
    SceneLight sun;
    sun.direction = settings.lightDirection;
    sun.color = settings.lightColor;
    return {sun};
}

// The crown terms from a comma list of scatter, transmission, sky, bounce (the bake's leaf-to-leaf light),
// lists (bounce from each side's neighbour lists), neighbours, or "none" (the tools' --crown-terms):
// every term not named is off. False with `*unknown` set to the first name that is none of them.
inline bool setCrownTerms(const std::string& list, RenderSettings* settings, std::string* unknown) {
    settings->crownScatter = settings->crownTransmission = settings->skyOcclusion = false;
    settings->leafBounce = settings->crownNeighbours = settings->leafNeighbours = false;
    if (list == "none") return true;
    size_t start = 0;
    while (start <= list.size()) {
        const size_t end = std::min(list.find(',', start), list.size());
        const std::string name = list.substr(start, end - start);
        bool* term = name == "scatter"        ? &settings->crownScatter
                     : name == "transmission" ? &settings->crownTransmission
                     : name == "sky"          ? &settings->skyOcclusion
                     : name == "bounce"       ? &settings->leafBounce
                     : name == "neighbours"   ? &settings->crownNeighbours
                     : name == "lists"        ? &settings->leafNeighbours
                                              : nullptr;
        if (!term) return *unknown = name, false;
        *term = true;
        start = end + 1;
    }
    return true;
}

}  // namespace canopy::render
