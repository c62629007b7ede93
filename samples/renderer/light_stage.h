// The light stage: everything that looks at the scene from the light, created once per scene and
// driven per frame the way an engine drives Canopy.
//   * Canopy (when the plan has a light pass): one canopy::Context and, per light, one
//     canopy::LightPass over the foliage, created here once. Each frame: setLight (a no-op when
//     the direction did not change) and recordLightPass into the frame's command buffer, leaving
//     the light map ready for the main pass's fragment shader. Without a light pass: a 1x1 empty
//     map (Zn = 1 > Zf = 0, count 0: "no foliage here") keeps the main pass's binding valid.
//   * The depth shadow map of the baseline (all casters) or of Canopy's occluder shadows: an
//     orthographic map fitted per frame to the casters along the light; a 1x1 stand-in when the
//     plan renders none.
// One directional light today; more lights (spot, point) add slots to `lights_`, each with its
// pass, its map and its binding, and the main pass binds them per light.
#pragma once

#include <canopy/canopy.h>
#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <string>
#include <vector>

#include "device_objects.h"
#include "frame_plan.h"
#include "render_settings.h"
#include "scene_drawing.h"

namespace canopy::render {

// What the main pass reads of the light stage in one frame.
struct LightFrame {
    glm::vec3 toLight{0.f, 1.f, 0.f};  // unit vector towards the light
    glm::mat4 shadowViewProj{1.f};     // world -> depth shadow map clip
    float normalOffset = 0.f;          // shadow lookups: world units along the normal
    float depthBias = 0.f;             // shadow map depth units
    glm::mat4 worldToLight{1.f};       // Canopy light map (identity without one)
};

class LightStage {
public:
    LightStage(host::VulkanHost& host, const scene::Scene& scene, const PackedScene& packed, const FramePlan& plan,
               const RenderSettings& settings, FeatureReport* report);
    LightStage(const LightStage&) = delete;
    LightStage& operator=(const LightStage&) = delete;

    // Per frame, before setLight: the frame's wind (canopy::setWind; nothing when the plan has no wind).
    void setWind(const WindDesc& wind);
    // Per frame, before recording: points the light (Canopy setLight + the depth map's fit).
    const LightFrame& setLight(const glm::vec3& direction);
    // Records the Canopy light pass(es); the command buffer's bindings are undefined afterwards.
    void recordLightPasses(VkCommandBuffer cmd);
    // Records the depth shadow map when the plan has one (else nothing).
    void recordDepthPass(VkCommandBuffer cmd, const SceneDrawing& scene) const;

    VkDescriptorImageInfo shadowMapBinding() const;
    VkDescriptorImageInfo lightMapBinding() const;
    // The Canopy light map (null without a light pass), in the main pass's read state after a frame.
    const LightPass* lightPass() const { return lights_.empty() ? nullptr : lights_.front(); }
    // Where the light map is left after each frame (the consumer state given to recordLightPass).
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
    void prepareStandIns();
    void fitShadowMap(const glm::vec3& toLight);
    static void collectMessage(MessageSeverity, const char* message, void* user);

    std::string messages_;  // before the Canopy objects: Canopy may report while being destroyed
    DeviceObjects objects_;
    const PackedScene& packed_;
    const FramePlan& plan_;
    uint32_t shadowMapSize_;
    Context* context_ = nullptr;
    std::vector<LightPass*> lights_;
    host::HostImage emptyLightMap_{}, shadowMap_{};
    VkSampler nearestSampler_ = VK_NULL_HANDLE, shadowSampler_ = VK_NULL_HANDLE;
    glm::vec4 canopyParams_{0.f};
    float receiverLogOverOpacity_ = 0.f;
    LightFrame frame_;
};

}  // namespace canopy::render
