// The light stage: everything that looks at the scene from the light, created once per scene and
// driven per frame the way an engine drives Canopy.
//   * Canopy (when the plan has a light pass): one canopy::Context, the foliage as one
//     canopy::FoliageMesh per tree asset (foliage_assets.h) and one instanced light pass. Each frame
//     one canopy::recordLightPassFrame: the light, the camera the cascades follow (a forest) or none
//     (a single tree: one map fitted to it), one FoliageDraw per asset; the map is left ready for
//     the main pass's fragment shader, which reads it through glsl/canopy_cascades.glsl. Without a
//     light pass: a 1x1 empty map (Zn = 1 > Zf = 0, count 0: "no foliage here") keeps the binding valid.
//   * The depth shadow map of the baseline (all casters) or of Canopy's occluder shadows
//     (shadow_cascades.h): one layer fitted to the casters, or the same number of camera-following
//     cascades as Canopy's map; a 1x1 stand-in when the plan renders none.
// One directional light today; more lights add passes (and AOV visibility components) here.
#pragma once

#include <canopy/canopy.h>
#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <memory>
#include <string>
#include <vector>

#include "device_objects.h"
#include "frame_plan.h"
#include "render_settings.h"
#include "scene_drawing.h"
#include "shadow_cascades.h"

namespace canopy::render {

class FoliageAssets;

// What the main pass reads of the light stage in one frame.
struct LightFrame {
    glm::vec3 toLight{0.f, 1.f, 0.f};  // unit vector towards the light
    ShadowCascades shadow;             // the depth map's layers
};

class LightStage {
public:
    LightStage(host::VulkanHost& host, const scene::Scene& scene, const PackedScene& packed, const FramePlan& plan,
               const RenderSettings& settings, FeatureReport* report);
    ~LightStage();
    LightStage(const LightStage&) = delete;
    LightStage& operator=(const LightStage&) = delete;

    // Per frame, before beginFrame: the frame's wind (LightPassFrame::wind; nothing when the plan has no wind).
    void setWind(const WindDesc& wind);
    // Per frame, before recording: the light and the camera the cascades follow; fits the depth map.
    const LightFrame& beginFrame(const glm::vec3& direction, const CascadeView& view);
    // Records Canopy's light pass (skipped while RenderSettings::reuseLightMap holds and nothing
    // moved); the command buffer's bindings are undefined afterwards.
    void recordLightPasses(VkCommandBuffer cmd);
    // Records the depth shadow map's layers when the plan has one (else nothing).
    void recordDepthPass(VkCommandBuffer cmd, const SceneDrawing& scene) const;
    // After recordLightPasses: the cascade block shading reads (count 0 without a light pass).
    CascadeShadingBlock cascadeShading() const;

    VkDescriptorImageInfo shadowMapBinding() const;
    VkDescriptorImageInfo lightMapBinding() const;
    // The Canopy light pass (null without one), and its first layer as a single map (the dump).
    const LightPass* lightPass() const { return pass_; }
    LightMapInfo firstLayerInfo() const;
    uint32_t cascadeCount() const { return cascades_; }
    // Where the light map is left after each frame (the consumer state given to recordLightPassFrame).
    static ImageState lightMapConsumer();
    LightPassOutcome outcome(uint64_t frames) const;
    // Scene-wide constants of Canopy's shading: x Canopy lighting, y model, z the receivers'
    // representative leaf transparency, w baked ambient; and that transparency's log(a)/(1-a).
    glm::vec4 canopyParams() const { return canopyParams_; }
    float receiverLogOverOpacity() const { return receiverLogOverOpacity_; }

private:
    void createCanopy(const scene::Scene& scene, const RenderSettings& settings, FeatureReport* report);
    void createEmptyLightMap(FeatureReport* report);
    void createShadowMap(const RenderSettings& settings, FeatureReport* report);
    void cullDepthCasters();
    void prepareStandIns();
    static void collectMessage(MessageSeverity, const char* message, void* user);

    std::string messages_;  // before the Canopy objects: Canopy may report while being destroyed
    DeviceObjects objects_;
    const PackedScene& packed_;
    const FramePlan& plan_;
    uint32_t shadowMapSize_;
    uint32_t cascades_ = 1;
    bool reuseMap_ = false;
    Context* context_ = nullptr;
    std::unique_ptr<FoliageAssets> assets_;
    LightPass* pass_ = nullptr;
    host::HostImage emptyLightMap_{}, shadowMap_{};
    std::vector<VkImageView> shadowLayers_;  // a render target per depth-map layer
    // Cascaded depth map: per layer, the caster instances whose box reaches its window, compacted
    // into one host-visible buffer of records each frame; ranges [layer * draws + draw] = (first, count).
    host::HostBuffer depthInstances_{};
    std::vector<std::pair<uint32_t, uint32_t>> depthRanges_;
    VkSampler nearestSampler_ = VK_NULL_HANDLE, shadowSampler_ = VK_NULL_HANDLE;
    glm::vec4 canopyParams_{0.f};
    float receiverLogOverOpacity_ = 0.f;
    LightFrame frame_;
    glm::vec3 direction_{0.f, -1.f, 0.f};
    CascadeView view_;
    WindDesc wind_{};                 // this frame's (FramePlan::wind)
    bool recorded_ = false;           // the map holds a frame's raster
    glm::vec3 recordedDirection_{0.f};
    CascadeView recordedView_;
    WindDesc recordedWind_{};
};

}  // namespace canopy::render
