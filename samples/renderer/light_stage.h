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
// Several lights (scene_lights.h): one instanced light pass per light over the same FoliageAssets:
// a directional light's cascades (or one fitted map), a spot's perspective layer, a point light's
// six faces; every light's shading data goes to the main pass in SceneLightsBlock. The depth shadow
// map follows light 0 (directional: its direction; otherwise the way from it to the foliage).
#pragma once

#include <canopy/canopy.h>
#include <canopy/lighting.h>
#include <canopy/single_tree.h>  // LightMapInfo: the one-layer view the dumps read
#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <memory>
#include <string>
#include <vector>

#include "crown_bounce.h"
#include "device_objects.h"
#include "frame_plan.h"
#include "render_settings.h"
#include "scene_drawing.h"
#include "scene_lights.h"
#include "shader_interface.h"
#include "shadow_cascades.h"

namespace canopy::render {

class FarCasterTiles;
class FoliageAssets;
class LodStage;

// What the main pass reads of the light stage in one frame.
struct LightFrame {
    glm::vec3 toLight{0.f, 1.f, 0.f};  // light 0: unit vector towards it (directional), or from the foliage's centre to it
    ShadowCascades shadow;             // the depth map's layers (along toLight)
    SceneLightsBlock lights{};         // every light as the shader reads it (complete after recordLightPasses)
    layout::SelfShadowShading selfShadow{};  // light 0's self-shadow maps (FramePlan::selfMaps; zero without)
};

class LightStage {
public:
    // `lod` (null without level of detail) is read by every recordLightPasses: its last build's
    // groups (the shading level, in every light's pass).
    LightStage(host::VulkanHost& host, const scene::Scene& scene, const PackedScene& packed, const FramePlan& plan,
               const RenderSettings& settings, const LodStage* lod, FeatureReport* report);
    ~LightStage();
    LightStage(const LightStage&) = delete;
    LightStage& operator=(const LightStage&) = delete;

    // Per frame, before beginFrame: the frame's wind (LightPassFrame::wind; nothing when the plan has no wind).
    void setWind(const WindDesc& wind);
    // Per frame, before recording: the lights (as many and of the kinds made) and the camera the
    // cascades follow; fits the depth map.
    const LightFrame& beginFrame(const std::vector<SceneLight>& lights, const CascadeView& view);
    // Records every light's Canopy pass (each skipped while RenderSettings::reuseLightMap holds and
    // nothing it depends on moved); the command buffer's bindings are undefined afterwards. After it,
    // frame() holds every light's shading data.
    void recordLightPasses(VkCommandBuffer cmd);
    const LightFrame& frame() const { return frame_; }
    // Records the depth shadow map's layers when the plan has one (else nothing).
    void recordDepthPass(VkCommandBuffer cmd, const SceneDrawing& scene) const;
    VkDescriptorImageInfo shadowMapBinding() const;
    // Light k's map as a sampler2DArray (k past the lights, or without a light pass: the empty map).
    VkDescriptorImageInfo lightMapBinding(uint32_t k) const;
    // The 1x1 empty map (RGBA32F sampler2DArray, nearest): the stand-in of every unused map slot.
    VkDescriptorImageInfo emptyMapBinding() const { return lightMapBinding(kShaderMaxLights); }
    // Light k's count image as a usampler2DArray (the stencil encodings' countArrayView; otherwise, k
    // past the lights, or without a light pass: an empty 1x1 R8_UINT one).
    VkDescriptorImageInfo lightCountBinding(uint32_t k) const;
    // Light 0's self-shadow maps and their counts (FramePlan::selfMaps; the empty maps without).
    VkDescriptorImageInfo selfShadowMapBinding() const;
    VkDescriptorImageInfo selfShadowCountBinding() const;
    // The light maps' encoding (RenderSettings::lightMapEncoding, or Rgba32f where the default stencil
    // encoding fell back) and whether the main pass reads counts from lightCountBinding.
    LightMapEncoding encoding() const { return encoding_; }
    bool stencilCounts() const;
    // Light k's Canopy pass (null without a light pass or past the lights), and light 0's first layer
    // as a single map (the dump; its count image is the whole count array).
    const LightPass* lightPass(uint32_t k = 0) const { return k < passes_.size() ? passes_[k].pass : nullptr; }
    LightMapInfo firstLayerInfo() const;
    uint32_t lightCount() const { return uint32_t(lights_.size()); }
    uint32_t cascadeCount() const { return cascades_; }
    // Where the light map is left after each frame (the consumer state given to recordLightPassFrame).
    static ImageState lightMapConsumer();
    LightPassOutcome outcome(uint64_t frames) const;
    // Scene-wide constants of Canopy's shading: x Canopy lighting, y model, z the receivers'
    // representative leaf transparency, w baked ambient; and that transparency's log(a)/(1-a).
    glm::vec4 canopyParams() const { return canopyParams_; }
    float receiverLogOverOpacity() const { return receiverLogOverOpacity_; }
    // The physical leaf's frame constants (FrameUniforms::crownLayer, crownSphere, options.z): the
    // scene's representative leaf as the crown's layer, the crown's sphere and the mean leaves on a
    // ray through it.
    const layout::LeafStackLayer& crownLayer() const { return crownLayer_; }
    glm::vec4 crownSphere() const { return crownSphere_; }
    float crownLeavesOnRay() const { return crownLeavesOnRay_; }
    glm::vec3 crownSkyTransmittance() const { return canopy::leafStackTransmittance(crownLayer_, crownLeavesOnRay_); }
    // A forest: crownSphere() holds the assets' crown radius only; receivers find their crown along the sun's ray.
    bool crownsAlongSunRay() const { return crownsAlongSunRay_; }
    // crown_neighbours' constants (crown_bounce.h) for the sun towards `toLight`, and the bake's sky.
    glm::vec4 crownNeighbours(const glm::vec3& toLight) const { return crownNeighboursFactor(crownBounce_, toLight); }
    glm::vec4 crownBounceSky() const { return glm::vec4(crownBounce_.record.sky, 0.f); }

private:
    void createCanopy(const scene::Scene& scene, const RenderSettings& settings, FeatureReport* report);
    void createFarCasterTiles(const scene::Scene& scene, const RenderSettings& settings, FeatureReport* report);
    void createPass(const SceneLight& light, const RenderSettings& settings, FeatureReport* report);
    void fillShaderLights();
    void createEmptyLightMap(FeatureReport* report);
    void createShadowMap(const RenderSettings& settings, FeatureReport* report);
    void cullDepthCasters();
    void prepareStandIns();
    const std::vector<FoliageDraw>& lodDraws();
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
    std::unique_ptr<FarCasterTiles> farTiles_;  // with lod_'s tiles (LodStage::tileFarCasters); before assets_ goes
    const LodStage* lod_ = nullptr;
    std::vector<FoliageDraw> lodLightDraws_;  // this frame's draws with level of detail (every light's)
    // One pass per light, with what its last record was made of (RenderSettings::reuseLightMap).
    struct Pass {
        LightType kind = LightType::Directional;
        LightPass* pass = nullptr;
        bool recorded = false;
        LightDesc recordedLight{};
        CascadeView recordedView;
        WindDesc recordedWind{};
    };
    std::vector<Pass> passes_;
    uint32_t selfShadowSlots_ = 0;  // light 0's pass's self-shadow slots (FramePlan::selfMaps)
    glm::vec3 sunColor_{1.f};
    glm::vec3 foliageCentre_{0.f};
    std::vector<SceneLight> lights_;  // this frame's, resolved
    LightMapEncoding encoding_;
    std::string encodingFallback_;  // why the default stencil encoding was replaced by Rgba32f (empty: it was not)
    host::HostImage emptyLightMap_{}, emptyCountMap_{}, shadowMap_{};
    std::vector<VkImageView> shadowLayers_;  // a render target per depth-map layer
    // Cascaded depth map: per layer, the caster instances whose box reaches its window, compacted
    // into one host-visible buffer of records each frame; ranges [layer * draws + draw] = (first, count).
    host::HostBuffer depthInstances_{};
    std::vector<std::pair<uint32_t, uint32_t>> depthRanges_;
    VkSampler nearestSampler_ = VK_NULL_HANDLE, shadowSampler_ = VK_NULL_HANDLE;
    glm::vec4 canopyParams_{0.f};
    float receiverLogOverOpacity_ = 0.f;
    layout::LeafStackLayer crownLayer_{};
    glm::vec4 crownSphere_{0.f};
    float crownLeavesOnRay_ = 0.f;
    CrownBounce crownBounce_;
    bool crownsAlongSunRay_ = false;
    LightFrame frame_;
    CascadeView view_;
    WindDesc wind_{};                 // this frame's (FramePlan::wind)
};

}  // namespace canopy::render
