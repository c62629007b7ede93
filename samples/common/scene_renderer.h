// Host-side offscreen renderer for a canopy::scene::Scene (world-space primitives classed
// Foliage / Occluder / Receiver), used by the `canopy` runner and the image tests.
//
// It renders with Vulkan 1.3 dynamic rendering into an RGBA32F colour target + D32 depth, from a
// look-at camera, under one directional light, and reads the linear float pixels back.
//
// Lighting::Canopy: the foliage goes through canopy::createLightPass / setLight / recordLightPass
// (recorded into the renderer's command buffer before the main pass); leaves are lit with Eq. 4
// (clamped to [0,1]) or the transmittance variant, Eq. 6 and Eq. 2 (baked per-vertex ambient when
// every foliage primitive has it, else the constant ambient; baked ambient already holds the leaf's
// base colour factor, C of Eq. 3, and is modulated by the base colour texture only); receivers
// (ground, trunk) get the light map's visibility (sect. 3.3). With occluderShadows (off by default) the trunk's
// own shadow comes from a depth shadow map of the occluders only (the light map holds foliage only).
//
// Lighting::Baseline (what Canopy is measured against): Lambert (two-sided for leaves: the normal
// is turned towards the viewer) + a standard depth shadow map rendered from the light over every
// caster (foliage alpha-tested, occluders), orthographic and fitted to the casters' bounds, with
// optional 3x3 PCF (off: one nearest tap), plus a constant ambient.
//
// Tonemap to 8 bits (tonemapToSrgb8): clamp linear RGB to [0,1], apply the sRGB OETF
// (IEC 61966-2-1 piecewise curve), round to nearest; alpha is written as 255 (the background is an
// opaque sky colour). Deterministic on lavapipe: no atomics anywhere in the image path.
#pragma once

#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "vulkan_host.h"

namespace canopy::render {

enum class Lighting { Baseline, Canopy };
// Which terms are lit (paper Fig. 3 panels): none = albedo only (unlit), ambient only, direct
// only, or both.
enum class Terms { None, Ambient, Direct, Complete };
// The values are scene_main.frag's kModel specialization constant.
enum class Model { Paper = 0, Transmittance = 1, Stepped = 2 };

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
    glm::vec3 ambientColor{0.22f, 0.25f, 0.30f};       // constant ambient (baseline)
    glm::vec3 background{0.55f, 0.70f, 0.90f};         // linear sky colour
    // The product's defaults: Canopy lighting with the transmittance model (the baseline stays
    // selectable: it is what Canopy is measured against).
    Lighting lighting = Lighting::Canopy;
    Terms terms = Terms::Complete;
    Model model = Model::Stepped;
    uint32_t shadowMapSize = 2048;
    bool pcf = true;
    uint32_t lightMapSize = 1024;   // Canopy mode
    bool captureLightMap = false;   // Canopy mode: read the light map back into RenderedImage::lightMap
    // Canopy mode: also render the occluders-only depth map so the trunk/branches cast sharp
    // shadows (on the ground and on themselves). Off by default (decision, see canopy_bench_frame):
    // the trunk and ground are receivers lit by the light map's partial estimate (paper sect. 3.3),
    // which is the paper's method; the extra depth pass and, above all, the extra tap per fragment
    // cost ~30% of a frame on lavapipe while only adding the trunk's own thin shadow.
    bool occluderShadows = false;
    // After the image: render the same frame this many more times, each in its own submission with
    // GPU timestamps, into RenderStats::frameTimings (benchmarks; 0 = none).
    uint32_t timedFrames = 0;
    // Static light and foliage: the light map is rasterised once and reused by the timed frames
    // (canopy::recordLightPass skips the raster). Off by default so benchmarks time a moving light.
    bool reuseLightMap = false;
    // Tests/comparisons: one pipeline carrying every surface path and the light pass's count
    // weighting, whatever the scene needs (the pre-feature-plan renderer). See docs/features.md.
    bool forceAllPaths = false;
};

// What the renderer decided to compile, create and allocate for a scene (docs/features.md).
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
    bool canopyContext = false;   // a canopy::Context was created by the renderer
    uint64_t lightPassRasters = 0;  // canopy::lightPassRasterCount after the last frame
    const FeatureDecision* find(const std::string& name) const {
        for (const FeatureDecision& f : features)
            if (f.name == name) return &f;
        return nullptr;
    }
    bool hasPipeline(const std::string& name) const {
        for (const PipelineUse& p : pipelines)
            if (p.name == name) return true;
        return false;
    }
    uint64_t totalBytes() const {
        uint64_t sum = 0;
        for (const ResourceUse& r : resources) sum += r.bytes;
        return sum;
    }
};
// {"features": {NAME: {"enabled": .., "reason": ..}}, "resources": [{"name", "bytes"}], "pipelines": [..]}
std::string featuresJson(const FeatureReport& report);

// GPU time of one frame, ns: the light-space passes (Canopy light pass and/or depth shadow map)
// and the main camera pass.
struct FrameTiming {
    double lightPassNs = 0.0;   // Canopy light pass (0 in baseline)
    double depthPassNs = 0.0;   // depth shadow map (all casters in baseline; occluders in Canopy)
    double mainPassNs = 0.0;
    double totalNs() const { return lightPassNs + depthPassNs + mainPassNs; }
};

// The decoded Canopy light map: R = Zn, G = Zf, B = opacity-weighted count, A = 1.
struct LightMapDump {
    uint32_t width = 0, height = 0;
    std::vector<float> rgba;
    float worldToLight[16]{};   // column-major
    float lightDirection[3]{};
};

struct Camera {
    glm::vec3 position, target, up{0.f, 1.f, 0.f};
    float fovYDegrees = 40.f;
};
// Bounds of every primitive's positions (all classes); false when the scene has no vertex.
// defaultCamera frames the foliage + occluders (the tree) from a 3/4 view, else the whole scene.
bool sceneBounds(const scene::Scene& scene, glm::vec3* lo, glm::vec3* hi);
Camera defaultCamera(const scene::Scene& scene, float aspect, float fovYDegrees = 40.f);

struct RenderedImage {
    uint32_t width = 0, height = 0;
    std::vector<float> rgba;   // linear, width*height*4, row 0 = top; alpha = 1 on geometry, 0 on sky
    std::vector<uint8_t> rgba8;  // tonemapped sRGB, see tonemapToSrgb8
    LightMapDump lightMap;       // when RenderSettings::captureLightMap (Canopy mode)
};

struct RenderStats {
    size_t primitives = 0, triangles = 0, foliageTriangles = 0, leaves = 0, textures = 0;
    Camera camera;
    std::vector<FrameTiming> frameTimings;  // RenderSettings::timedFrames entries
    FeatureReport features;
};

std::vector<uint8_t> tonemapToSrgb8(const std::vector<float>& rgba);

// Renders `scene` (a scene without foliage renders without any Canopy object: receivers and
// occluders lit by Lambert + ambient, unshadowed unless occluderShadows); returns false with `error` set (never throws). The host's device is used for
// everything and left idle.
bool renderScene(host::VulkanHost& host, const scene::Scene& scene, const RenderSettings& settings,
                 RenderedImage* out, RenderStats* stats, std::string* error);

// A small hand-made tree (trunk box, a few hundred leaf quads with an alpha-masked texture, an
// optional ground) for tests that must not depend on the procedural generator.
scene::Scene makeTestTree(uint32_t leafCount = 300, uint32_t seed = 7, bool ground = true);

}  // namespace canopy::render
