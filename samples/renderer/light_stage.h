// The light stage: everything that looks at the scene from the lights, created once per scene and
// driven per frame the way an engine drives Canopy.
//   * Canopy (when the plan has a light pass): one canopy::Context and, per light, one
//     canopy::LightPass over the foliage (canopy_light_passes.h: directional through the single-tree
//     API, spot and point through the instanced API), each with its own map. Each frame the lights
//     are placed (setLights) and their passes recorded into the frame's command buffer, leaving every
//     map ready for the main pass's fragment shader. Without a light pass: a 1x1 empty map (Zn = 1 >
//     Zf = 0, count 0: "no foliage here") keeps the main pass's bindings valid.
//   * The depth shadow map of the baseline (all casters) or of Canopy's occluder shadows: an
//     orthographic map along light 0 (directional) fitted per frame to the casters; a 1x1 stand-in
//     when the plan renders none. The other lights get no wood shadow.
// What the main pass reads per frame is LightFrame: light 0's shadow-map fit and every light's
// shading data (SceneLightsBlock), complete after recordLightPasses.
#pragma once

#include <canopy/canopy.h>
#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <memory>
#include <string>
#include <vector>

#include "canopy_light_passes.h"
#include "device_objects.h"
#include "frame_plan.h"
#include "render_settings.h"
#include "scene_drawing.h"
#include "shader_interface.h"

namespace canopy::render {

// What the main pass reads of the light stage in one frame.
struct LightFrame {
    glm::vec3 toLight{0.f, 1.f, 0.f};  // light 0: unit vector towards it (directional), or towards the foliage's centre
    glm::mat4 shadowViewProj{1.f};     // world -> depth shadow map clip (along light 0)
    float normalOffset = 0.f;          // shadow lookups: world units along the normal
    float depthBias = 0.f;             // shadow map depth units
    glm::mat4 worldToLight{1.f};       // light 0's Canopy map (identity without one)
    SceneLightsBlock lights{};         // every light as the shader reads it
};

class LightStage {
public:
    LightStage(host::VulkanHost& host, const scene::Scene& scene, const PackedScene& packed, const FramePlan& plan,
               const RenderSettings& settings, FeatureReport* report);
    ~LightStage();
    LightStage(const LightStage&) = delete;
    LightStage& operator=(const LightStage&) = delete;

    // Per frame, before setLights: the frame's wind (canopy::setWind / LightPassFrame::wind; nothing when the plan has no wind).
    void setWind(const WindDesc& wind);
    // Per frame, before recording: places the lights (as many and of the kinds made; frameLights).
    void setLights(const std::vector<SceneLight>& lights);
    // Records the Canopy light passes; the command buffer's bindings are undefined afterwards. After it,
    // frame() holds every light's shading data.
    void recordLightPasses(VkCommandBuffer cmd);
    // Records the depth shadow map when the plan has one (else nothing).
    void recordDepthPass(VkCommandBuffer cmd, const SceneDrawing& scene) const;
    const LightFrame& frame() const { return frame_; }

    VkDescriptorImageInfo shadowMapBinding() const;
    // Light k's map as a sampler2DArray (k past the lights, or without a light pass: the empty map).
    VkDescriptorImageInfo lightMapBinding(uint32_t k) const;
    // Light k's Canopy pass (null without a light pass or past the lights), in the main pass's read state after a frame.
    const LightPass* lightPass(uint32_t k = 0) const;
    uint32_t lightCount() const { return uint32_t(lights_.size()); }
    // Where the light maps are left after each frame (the consumer state given to Canopy).
    static ImageState lightMapConsumer() { return CanopyLightPasses::consumer(); }
    LightPassOutcome outcome(uint64_t frames) const;
    // Scene-wide constants of Canopy's shading: x Canopy lighting, y model, z the receivers'
    // representative leaf transparency, w baked ambient; and that transparency's log(a)/(1-a).
    glm::vec4 canopyParams() const { return canopyParams_; }
    float receiverLogOverOpacity() const { return receiverLogOverOpacity_; }

private:
    void createEmptyLightMap(FeatureReport* report);
    void createShadowMap(const RenderSettings& settings, FeatureReport* report);
    void prepareStandIns();
    void fitShadowMap(const glm::vec3& toLight);
    void fillShaderLights();

    DeviceObjects objects_;
    const PackedScene& packed_;
    const FramePlan& plan_;
    uint32_t shadowMapSize_;
    glm::vec3 sunColor_;
    glm::vec3 foliageCentre_{0.f};
    std::vector<SceneLight> lights_;  // this frame's, resolved
    std::unique_ptr<CanopyLightPasses> canopy_;
    host::HostImage emptyLightMap_{}, shadowMap_{};
    VkImageView emptyLightMapArray_ = VK_NULL_HANDLE;
    VkSampler nearestSampler_ = VK_NULL_HANDLE, shadowSampler_ = VK_NULL_HANDLE;
    glm::vec4 canopyParams_{0.f};
    float receiverLogOverOpacity_ = 0.f;
    LightFrame frame_;
};

}  // namespace canopy::render
