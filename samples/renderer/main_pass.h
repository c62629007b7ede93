// The main pass: the camera's view of the scene into the frame's render targets. Per frame it
// writes the frame's uniforms (camera, light, the light stage's matrices), points set 1 at the
// light stage's maps, and records every draw with its pipeline (one per surface kind), its
// texture set and the frame's set.
//
// RenderTargets are the attachments the pass renders: the linear RGBA32F colour, a D32 depth and,
// with RenderSettings::aovs, the AOV attachments (shader_interface.h, kAovLocation*), read back by
// name. With RenderSettings::temporalV (FramePlan::temporalV) two sets of V history attachments
// (kTemporalLocation*) take turns: one frame writes one set while it reads the other, last frame's,
// through kBindingTemporalHistory (docs/lights.md, "The moving sun"). FrameState is what one frame in flight owns (its uniform buffer and set 1);
// VulkanHost::submitAndWait keeps one frame in flight, an engine with N frames in flight keeps N.
#pragma once

#include <canopy/canopy_layouts.h>

#include <glm/glm.hpp>

#include <vector>

#include "camera.h"
#include "device_objects.h"
#include "frame_plan.h"
#include "light_stage.h"
#include "render_settings.h"
#include "scene_drawing.h"

namespace canopy::render {

struct Camera;

struct RenderTarget {
    const char* name;
    host::HostImage image;
};

struct RenderTargets {
    VkExtent2D extent{};
    RenderTarget color{"color", {}};  // linear RGBA32F; alpha = 1 on geometry, 0 on sky
    RenderTarget depth{"depth", {}};
    // With AOVs, in location order after the colour: position + class, normal, visibility (one
    // attachment per kAovLightsPerAttachment lights). Empty without AOVs.
    std::vector<RenderTarget> aovs;
};

struct FrameState {
    host::HostBuffer uniforms;   // FrameUniforms, host-visible
    host::HostBuffer lights;     // SceneLightsBlock, host-visible
    VkDescriptorSet frameSet = VK_NULL_HANDLE;
};

// The light of one frame as the main pass shades it.
struct FrameLighting {
    const LightFrame& light;          // the light stage's fit for this frame
    glm::vec3 lightColor;
    layout::WindFrame wind{};         // the frame's wind block (zeros: at rest)
};

class LodStage;
class ImpostorStage;

class MainPass {
public:
    MainPass(host::VulkanHost& host, const SceneLayouts& layouts, const PackedScene& packed, const FramePlan& plan,
             const RenderSettings& settings, FeatureReport* report);

    // This frame's uniforms and set 1 (the light stage's current maps and lights): after the light
    // stage recorded its passes (the spot and point matrices are Canopy's fit of that record) and
    // before record().
    void prepareFrame(const Camera& camera, const FrameLighting& lighting, const LightStage& lights);
    // Set 1's wind weights (WindStream), written once after construction.
    void bindWindVertices(const VkDescriptorBufferInfo& windVertices);
    void bindNeighbourSun(const VkDescriptorBufferInfo& neighbourSun);
    // Level of detail (lod_stage.h), once after construction: the leaf-centre stream and the buffer
    // of per-frame instance records.
    void createLod(const LodStage& lod, FeatureReport* report);
    // Per frame, after LodStage::build: each LOD asset's foliage becomes one draw per shading level
    // (its index prefix; its instances' records in their own buffer, the level's growth and the
    // instance's fade beside them).
    // `impostorFades` (the far tier, impostor_stage.h): per LOD asset and instance, 1 drops the
    // instance's leaves, a fade in (0, 1) dithers them out (scene_main.frag).
    // Every instanced draw keeps only the instances whose bounding sphere reaches `frustum` (the
    // camera's: the cost follows what is in view, not the forest), and an instanced set's other draws
    // (trunks) leave out the instances `trunkless` names (ImpostorStage::trunkless, per LOD asset).
    void prepareLod(const LodStage& lod, const ViewFrustum& frustum, const std::vector<std::vector<float>>* impostorFades = nullptr,
                    const std::vector<std::vector<uint8_t>>* trunkless = nullptr);
    // Instance records the last prepareLod kept (the instanced draws' instances in view).
    uint32_t drawnInstances() const { return drawnInstances_; }
    // The far tier, drawn after the leaves inside the pass (null: none).
    void setImpostors(const ImpostorStage* impostors) { impostors_ = impostors; }
    void record(VkCommandBuffer cmd, const SceneDrawing& scene) const;
    const RenderTargets& targets() const { return targets_; }
    // The state record() leaves the colour target in.
    static constexpr VkImageLayout kColorLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;

private:
    // One set of the V history: V of lights 0..3 and 4..7 (the latter only with more than 4 lights;
    // else a null image) and the world position, each a one-layer array image (the view both the
    // attachment and the sampler2DArray use).
    struct HistorySet {
        host::HostImage visibility{}, visibility4{}, position{};
    };

    void createTargets(FeatureReport* report);
    void createHistory(FeatureReport* report);
    // The history barriers of this frame: last frame's set to be sampled, this frame's to be written.
    void recordHistoryBarriers(VkCommandBuffer cmd) const;
    void appendHistoryAttachments(std::vector<VkRenderingAttachmentInfo>* attachments) const;
    void createFrameState(VkDescriptorSetLayout frameSetLayout, FeatureReport* report);
    void beginRendering(VkCommandBuffer cmd) const;

    DeviceObjects objects_;
    const PackedScene& packed_;
    const FramePlan& plan_;
    const RenderSettings& settings_;
    RenderTargets targets_;
    FrameState frame_;
    // Level of detail: per packed draw its LOD asset (-1: drawn as packed), the leaf centres
    // (kBindingLeafCentre), this frame's instance records, their growth and fade (kBindingLodInstance;
    // one zero record without LOD) and draws.
    std::vector<int> lodAssetOfDraw_;
    std::vector<int> setAssetOfDraw_;  // per packed draw of an instanced set: the set's LOD asset (-1: none)
    host::HostBuffer leafCentres_{}, lodInstances_{}, lodValues_{};
    std::vector<Draw> frameDraws_;
    uint32_t drawnInstances_ = 0;
    const ImpostorStage* impostors_ = nullptr;
    // Temporal V: the two sets, the frames rendered so far, this frame's written set, whether the
    // other holds last frame, and last frame's world -> clip.
    HistorySet history_[2];
    std::vector<std::pair<uint32_t, host::HostImage>> historyGaps_;  // temporalGapLocation's stand-ins by location
    uint64_t historyFrames_ = 0;
    uint32_t historyWrite_ = 0;
    bool historyValid_ = false;
    glm::mat4 previousViewProj_{1.f};
};

}  // namespace canopy::render
