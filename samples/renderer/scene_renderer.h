// The sample renderer: a persistent, host-side offscreen renderer for a canopy::scene::Scene
// (world-space primitives classed Foliage / Occluder / Receiver), used by the `canopy` runner,
// the image tests and the frame benchmark. It is the code an engine programmer would copy to put
// Canopy into a frame: created once per scene, then one renderFrame per frame, which calls
// canopy::setLight and canopy::recordLightPass exactly as an engine would.
//
//   SceneRenderer::create(host, scene, settings)      once: frame plan, scene GPU resources,
//                                                     Canopy context + light pass, pipelines, targets
//   renderer->renderFrame(frame, &image, &timing)     per frame: light stage -> main pass -> readback
//
// It renders with Vulkan 1.3 dynamic rendering into an RGBA32F colour target + D32 depth, from a
// look-at camera, under one directional light, and reads the linear float pixels back.
//
// Lighting::Canopy: the foliage goes through the Canopy light pass (recorded into the renderer's
// command buffer before the main pass); leaves are lit with Eq. 4 (clamped to [0,1]) or the
// transmittance variant, Eq. 6 and Eq. 2 (baked per-vertex ambient when every foliage primitive has
// it, else the constant ambient; baked ambient already holds the leaf's base colour factor, C of
// Eq. 3, and is modulated by the base colour texture only); receivers (ground, trunk) get the light
// map's visibility (sect. 3.3). With occluderShadows (off by default) the trunk's own shadow comes
// from a depth shadow map of the occluders only (the light map holds foliage only).
//
// Lighting::Baseline (what Canopy is measured against): Lambert (two-sided for leaves: the normal
// is turned towards the viewer) + a standard depth shadow map rendered from the light over every
// caster (foliage alpha-tested, occluders), orthographic and fitted to the casters' bounds, with
// optional 3x3 PCF (off: one nearest tap), plus a constant ambient.
//
// The parts (docs/architecture.md, "Sample renderer"): frame_plan (which features and why),
// scene_geometry + scene_resources (the scene on the CPU and the GPU), pipelines, light_stage
// (Canopy and the depth shadow map), main_pass, readback. Deterministic on lavapipe: no atomics
// anywhere in the image path. Nothing throws across this header: failures return false with
// `error` set.
#pragma once

#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <memory>
#include <string>
#include <vector>

#include "camera.h"
#include "frame_plan.h"
#include "readback.h"
#include "render_settings.h"
#include "scene_geometry.h"
#include "shadow_cascades.h"
#include "vulkan_host.h"

namespace canopy::render {

// What may change every frame.
struct FrameParams {
    Camera camera;
    glm::vec3 lightDirection{-0.45f, -1.0f, -0.35f};  // direction light 0 travels (when it is directional)
    glm::vec3 lightColor{1.0f, 0.96f, 0.9f};
    // Every light this frame, as many and of the kinds the renderer was made with (scene_lights.h,
    // frameLights below). Empty: the renderer's lights, light 0 (when directional) along lightDirection
    // with lightColor.
    std::vector<SceneLight> lights;
    bool readBack = true;          // copy the colour target into the RenderedImage
    bool captureLightMap = false;  // also the decoded light map (Canopy mode with a light pass)
    bool timed = false;            // GPU timestamps around the stages, into FrameTiming
    WindDesc wind{};               // RenderSettings::wind: this frame's wind (time, direction, strength, gust)
};

// The lights of one frame: FrameParams::lights, or the created ones with light 0 (when directional)
// along frame.lightDirection with frame.lightColor. False when their number or kinds differ from
// `created` (a light's kind and count are fixed: each has its own pass and map).
bool frameLights(const std::vector<SceneLight>& created, const FrameParams& frame, std::vector<SceneLight>* out,
                 std::string* error);

class SceneLayouts;
class SceneResources;
class LightStage;
class ScenePipelines;
class MainPass;
class WindStream;
class NeighbourSunStream;
class LodStage;
class ImpostorStage;
struct SceneLod;

class SceneRenderer {
public:
    // Everything the scene and the settings need, made once. The scene is not referenced afterwards.
    // A scene without foliage gets no Canopy object at all (docs/features.md).
    static std::unique_ptr<SceneRenderer> create(host::VulkanHost& host, const scene::Scene& scene,
                                                 const RenderSettings& settings, std::string* error);
    // As create, for a caller that needs the scene's instance transforms no more: each set's
    // `transforms` is emptied (its name kept) as soon as the renderer's instance records hold them,
    // before the light stage and the pipelines are made, so that a forest's placements are never held
    // twice at creation's peak (docs/forest.md, "glTF forests", memory). Emptied on failure too.
    static std::unique_ptr<SceneRenderer> createReleasingTransforms(host::VulkanHost& host, scene::Scene* scene,
                                                                    const RenderSettings& settings, std::string* error);
    ~SceneRenderer();
    SceneRenderer(const SceneRenderer&) = delete;
    SceneRenderer& operator=(const SceneRenderer&) = delete;

    // The frame the settings describe: defaultCamera() with the settings' camera overrides, their light.
    bool frameFromSettings(FrameParams* frame, std::string* error) const;
    // Records, submits and waits for one frame; `image` and `timing` may be null.
    bool renderFrame(const FrameParams& frame, RenderedImage* image, FrameTiming* timing, std::string* error);

    // The baked ambient of `scene` (its primitives as at creation, re-baked) for the next frames;
    // false when the renderer was made without baked ambient.
    bool updateBakedAmbient(const scene::Scene& scene);

    // The feature plan with its reasons, the resources and pipelines created, Canopy's raster count.
    FeatureReport featureReport() const;
    // What the scene stores and draws; with level of detail, what the last frame's shading drew.
    SceneCounts counts() const;
    const Camera& defaultCamera() const { return defaultCamera_; }
    const RenderSettings& settings() const { return settings_; }

private:
    SceneRenderer(host::VulkanHost& host, const RenderSettings& settings);
    static std::unique_ptr<SceneRenderer> createFrom(host::VulkanHost& host, const scene::Scene& scene, scene::Scene* releasable,
                                                     const RenderSettings& settings, std::string* error);
    // `releasable`: null, or the scene whose instance transforms go once the records are written.
    void build(const scene::Scene& scene, SceneLod* lod, scene::Scene* releasable);
    void recordFrame(VkCommandBuffer cmd, const FrameParams& frame, const Camera& camera);
    // The frustum the cascades follow for `camera` (its near plane, the shadow distance).
    CascadeView cascadeView(const Camera& camera) const;
    // RenderSettings::innerCascadesReach from the view, with the far tier on: the distance beyond which
    // every LOD instance's full-detail leaf is below kInnerReachLeafPixels (0 without the far tier:
    // the splits follow the shadow distance).
    float innerCascadesReach(float tanHalfFovY) const;
    static constexpr float kInnerReachLeafPixels = 1.f;

    host::VulkanHost& host_;
    RenderSettings settings_;
    std::vector<SceneLight> createdLights_;  // createdLights(settings_): their number and kinds are fixed
    PackedScene packed_;
    FramePlan plan_;
    FeatureReport created_;  // resources and pipelines, as the parts made them
    Camera defaultCamera_;
    uint64_t frames_ = 0;
    // Over every LOD instance: the largest full-detail leaf edge and crown radius, world units.
    float lodLeafExtent_ = 0.f, lodCrownExtent_ = 0.f;
    // The parts, in creation order (destroyed in reverse).
    std::unique_ptr<SceneLayouts> layouts_;
    std::unique_ptr<SceneResources> resources_;
    std::unique_ptr<LodStage> lod_;  // RenderSettings::lod with some asset to draw at lower detail
    std::unique_ptr<ImpostorStage> impostors_;  // RenderSettings::impostors: the far tier
    std::unique_ptr<LightStage> lights_;
    std::unique_ptr<ScenePipelines> pipelines_;
    std::unique_ptr<MainPass> mainPass_;
    std::unique_ptr<WindStream> wind_;
    std::unique_ptr<NeighbourSunStream> neighbourSun_;
    std::unique_ptr<Readback> readback_;
};

// ---- one image, the way the tests and older callers ask for it ----

struct RenderStats {
    size_t primitives = 0, triangles = 0, foliageTriangles = 0, leaves = 0, textures = 0;
    Camera camera;
    std::vector<FrameTiming> frameTimings;  // RenderSettings::timedFrames entries
    FeatureReport features;
};

// Creates a SceneRenderer, renders the frame the settings describe (and RenderSettings::timedFrames
// more, timed, without readback) and fills `stats`. `out`, `stats` and `error` may be null. The
// host's device is left idle.
bool renderScene(host::VulkanHost& host, const scene::Scene& scene, const RenderSettings& settings,
                 RenderedImage* out, RenderStats* stats, std::string* error);

}  // namespace canopy::render
