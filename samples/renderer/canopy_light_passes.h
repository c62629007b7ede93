// Canopy's part of the light stage: one canopy::LightPass per scene light, made once with the
// renderer, placed and recorded every frame the way an engine drives Canopy.
//   * directional: the single-tree API (createLightPass over the foliage in world space; setLight each
//     frame, a no-op when the direction did not change; recordLightPass);
//   * spot, point: the instanced API over one shared FoliageMesh of the foliage in world space, drawn
//     by one identity instance (createInstancedLightPass with the light's type; recordLightPassFrame
//     with the frame's LightDesc). A spot light's map is one perspective layer, a point light's six.
// After record(), shading(k) is light k's Canopy shading block (LightCascadesInfo::shading) and
// binding(k) its map as a sampler2DArray (every type: a 2D-array view).
#pragma once

#include <canopy/canopy.h>
#include <canopy/scene.h>

#include <string>
#include <vector>

#include "device_objects.h"
#include "frame_plan.h"
#include "render_settings.h"

namespace canopy::render {

class CanopyLightPasses {
public:
    // `lights`: the created lights, resolved (resolveLight: range and colour set). Adds the passes'
    // memory and pipelines to `report`. `translucentLeaves`: some leaf has transparency > 0 (the count
    // is then opacity-weighted, as Canopy decides from the geometry).
    CanopyLightPasses(host::VulkanHost& host, const scene::Scene& scene, const std::vector<SceneLight>& lights,
                      const RenderSettings& settings, bool translucentLeaves, bool wind, FeatureReport* report);
    ~CanopyLightPasses();
    CanopyLightPasses(const CanopyLightPasses&) = delete;
    CanopyLightPasses& operator=(const CanopyLightPasses&) = delete;

    // Per frame, before record: where each light is (resolved, as many and of the kinds made).
    void place(const std::vector<SceneLight>& lights);
    // Per frame with wind, before record: the frame's wind for every pass.
    void setWind(const WindDesc& wind);
    // Records every light's pass into `cmd`; the command buffer's bindings are undefined afterwards.
    void record(VkCommandBuffer cmd);

    uint32_t count() const { return uint32_t(passes_.size()); }
    const LightPass* pass(uint32_t k) const { return passes_[k].pass; }
    // Valid after record (directional: after place).
    LightCascadesInfo info(uint32_t k) const { return lightCascadesInfo(passes_[k].pass); }
    VkDescriptorImageInfo binding(uint32_t k) const;
    // Where each map is left after a frame (the consumer state given to Canopy).
    static ImageState consumer();
    // The first light's pass variant (count weighting) and the raster count summed over the passes.
    LightPassOutcome outcome(uint64_t frames) const;

private:
    struct Slot {
        LightKind kind = LightKind::Directional;
        LightPass* pass = nullptr;
        LightDesc frameLight;  // spot, point: this frame's light
    };
    static void collectMessage(MessageSeverity, const char* message, void* user);
    void createDirectional(const scene::CanopyGeometry& geometry, const RenderSettings& settings, FeatureReport* report);
    void createLocal(const scene::CanopyGeometry& geometry, LightKind kind, const RenderSettings& settings, FeatureReport* report);
    bool countWeighting_ = false;
    bool wind_ = false;
    WindDesc windDesc_{};
    void addMemory(const MemoryReport& memory, const std::string& prefix, FeatureReport* report) const;

    std::string messages_;  // before the Canopy objects: Canopy may report while being destroyed
    DeviceObjects objects_;
    Context* context_ = nullptr;
    FoliageMesh* mesh_ = nullptr;  // the foliage in world space for the spot and point passes
    std::vector<Slot> passes_;
};

}  // namespace canopy::render
