// The renderer's layouts and pipelines. SceneLayouts: the two descriptor-set layouts (set 0 the
// draw's texture, set 1 the frame) and the pipeline layouts of the depth shadow pass (set 0 only)
// and of the main pass. ScenePipelines: only the pipelines the frame plan enables — the depth
// shadow pipeline when the depth map is rendered, and the main pass either as one pipeline with
// every surface path (baseline, forceAllPaths) or one per surface kind present (leaves, receivers),
// each specialised on the plan (scene_main.frag's constant_id 0..6, no shader copies).
#pragma once

#include <cstdint>

#include "device_objects.h"
#include "frame_plan.h"
#include "render_settings.h"
#include "scene_geometry.h"

namespace canopy::render {

inline constexpr VkFormat kColorFormat = VK_FORMAT_R32G32B32A32_SFLOAT;
inline constexpr VkFormat kDepthFormat = VK_FORMAT_D32_SFLOAT;
// The V history (RenderSettings::temporalV): V in [0, 1] to half precision (a step of 2^-11 near 1),
// the world position to full precision (the rejection compares it to a fraction of a pixel).
inline constexpr VkFormat kTemporalVisibilityFormat = VK_FORMAT_R16G16B16A16_SFLOAT;
inline constexpr VkFormat kTemporalPositionFormat = VK_FORMAT_R32G32B32A32_SFLOAT;
inline constexpr VkFormat kTemporalGapFormat = VK_FORMAT_R8_UNORM;  // temporalGapLocation's stand-ins, never stored

class SceneLayouts {
public:
    explicit SceneLayouts(host::VulkanHost& host);
    VkDescriptorSetLayout textureSet = VK_NULL_HANDLE, frameSet = VK_NULL_HANDLE;
    VkPipelineLayout shadowPass = VK_NULL_HANDLE, mainPass = VK_NULL_HANDLE;
    static constexpr VkPushConstantRange kPush{VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0,
                                               sizeof(DrawPush)};

private:
    DeviceObjects objects_;
};

class ScenePipelines {
public:
    // Adds the pipelines it made, with their specialization constants, to `report`.
    ScenePipelines(host::VulkanHost& host, const SceneLayouts& layouts, const FramePlan& plan,
                   const RenderSettings& settings, FeatureReport* report);

    VkPipeline shadowPass() const { return shadow_; }  // null without a depth pass
    VkPipeline mainPassFor(const Draw& draw) const;

private:
    VkPipeline createShadowPipeline(VkPipelineLayout layout, uint32_t stride);
    VkPipeline createMainPipeline(VkPipelineLayout layout, const FramePlan& plan, const RenderSettings& settings,
                                  SurfacePath surface, const char* name, FeatureReport* report);
    // `code` with the pipeline's constants frozen (host::specializeSpirv), or `unspecialized` when the
    // optimiser refuses it.
    VkShaderModule specializedShader(const uint32_t* code, size_t bytes, const VkSpecializationInfo& specialization,
                                     VkShaderModule unspecialized);

    DeviceObjects objects_;
    VkShaderModule mainVert_, mainFrag_;  // the unspecialised main shaders, the fallback
    VkPipeline shadow_ = VK_NULL_HANDLE;
    VkPipeline all_ = VK_NULL_HANDLE, leaves_ = VK_NULL_HANDLE, receivers_ = VK_NULL_HANDLE;
};

}  // namespace canopy::render
