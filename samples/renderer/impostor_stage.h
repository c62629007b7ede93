// The far tier of level of detail (RenderSettings::impostors, docs/lod.md "The far tier"): a tree whose
// crown projects below a few pixels is drawn as one quad that reads its asset's atlas
// (impostor_atlas.h) instead of its leaves. Created once with the LOD stage: one atlas per LOD asset,
// baked by the sample renderer's own passes, in a host-visible storage buffer. Per frame, build()
// gives every instance a fade from its crown's projected diameter D in pixels: 0 (leaves only) for
// D >= 1.5 P, 1 (impostor only) for D <= P, linear between (P = RenderSettings::impostorPixels). In the
// band both are drawn and the same screen-space dither (impostor_common.glsl) gives each pixel to one of
// them, so the switch is a blend over distance that does not flicker under a still camera. The main
// pass drops the instances with fade 1 from the leaf draws and tells scene_main.frag the others'
// fades; record() draws the impostors inside the main pass, after the leaves.
// Trunks stay geometry, left out below kTrunklessPixels (trunkless()); in the light pass a tree drawn as
// its impostor alone casts RenderSettings::impostorLightLeaves grown leaves that carry the crown's
// count (LodStage::build), not a quad (the stencil encodings count fragments: docs/lod.md).
#pragma once

#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <string>
#include <vector>

#include "camera.h"
#include "device_objects.h"
#include "frame_plan.h"
#include "impostor_atlas.h"
#include "render_settings.h"
#include "scene_geometry.h"

namespace canopy::render {

class LodStage;

// Why `settings` cannot have impostors (empty: they can, or they are off).
std::string impostorSettingsError(const RenderSettings& settings);

// The fade of a crown of world radius `radius` whose centre is `distance` from the eye, in an image
// `viewportHeight` pixels high with tan(fovY / 2) = tanHalfFovY (see above).
float impostorFade(float radius, float distance, float tanHalfFovY, float viewportHeight, float switchPixels);

class ImpostorStage {
public:
    // Bakes every LOD asset's atlas (`scene` is the renderer's drawn scene) and makes the pipeline for the
    // main pass's attachments (its colour attachment count). Throws on failure.
    ImpostorStage(host::VulkanHost& host, const scene::Scene& scene, const LodStage& lod, const PackedScene& packed,
                  const RenderSettings& settings, FeatureReport* report);

    // Per frame, before the main pass records: every LOD instance's fade and this frame's impostor records.
    void build(const Camera& camera, const glm::vec3& toLight, const glm::vec3& lightColor);
    // Per LOD asset, per instance of its set (in the set's order): the fade of the last build.
    const std::vector<std::vector<float>>& fades() const { return fades_; }
    // Per LOD asset and instance: 1 where the last build found the tree an impostor alone with its crown
    // below kTrunklessPixels across, whose trunk the main pass then leaves out (a trunk a twentieth of
    // the crown is then below 0.6 pixel wide; the atlas is of the foliage alone). 12, the default switch,
    // not 6: the trunks of the crowns 6-12 px across (336 triangles each, at full detail) were most of
    // what the main pass's far tier grew by with 10x the trees (docs/lod.md "The vista").
    static constexpr float kTrunklessPixels = 12.f;
    const std::vector<std::vector<uint8_t>>& trunkless() const { return trunkless_; }
    // Inside the main pass's rendering, after its draws.
    void record(VkCommandBuffer cmd) const;
    // Impostors the last build drew (fade > 0 and the crown in view: the others are culled on the CPU),
    // and the atlas bytes of asset a.
    uint64_t drawnImpostors() const;
    uint64_t atlasBytes(size_t asset) const { return assets_[asset].atlas.words.size() * sizeof(uint32_t); }
    size_t assetCount() const { return assets_.size(); }

private:
    // This frame's records of an asset: first the trees in the blend band (fade < 1: their texels' own
    // depth, as the leaves they share the tree's pixels with), then the impostors alone front to back
    // in kDepthBands bands of distance, each band drawn for every asset before the next, at one depth
    // per quad (half the crown's radius in front of its centre): without gl_FragDepth the early depth
    // test drops the texels nearer trees hide, most of the far tier's fragments at the horizon.
    static constexpr uint32_t kDepthBands = 16;
    struct Asset {
        ImpostorAtlas atlas;
        uint32_t firstInstance = 0, instances = 0;  // its set's instance records (PackedScene::instances)
        host::HostBuffer words{};
        host::HostBuffer rects{};  // per view: the cell's rectangle the crown covers (impostor_main.vert)
        VkDescriptorSet set = VK_NULL_HANDLE;
        uint32_t firstRecord = 0, drawn = 0;  // this frame's impostor records
        uint32_t texelDepth = 0;              // of them, the first texelDepth are in the blend band
        uint32_t bandEnd[kDepthBands] = {};   // the impostors alone: depth band b ends at firstRecord + bandEnd[b]
    };
    void createPipeline(uint32_t colorAttachments, bool texelDepth, VkPipeline* out, FeatureReport* report);
    void bindAsset(VkCommandBuffer cmd, const Asset& asset) const;

    DeviceObjects objects_;
    const PackedScene& packed_;
    const RenderSettings& settings_;
    std::vector<Asset> assets_;
    std::vector<std::vector<float>> fades_;
    std::vector<std::vector<uint8_t>> trunkless_;
    host::HostBuffer records_{};
    VkDescriptorSetLayout setLayout_ = VK_NULL_HANDLE;
    VkPipelineLayout layout_ = VK_NULL_HANDLE;
    VkPipeline pipeline_ = VK_NULL_HANDLE;      // the texels' own depth (gl_FragDepth)
    VkPipeline flatPipeline_ = VK_NULL_HANDLE;  // the quad's depth: early depth tests
    struct Push {
        glm::mat4 viewProj;
        glm::vec4 cameraPosition, toLight, lightColor, asset;
    } push_{};
};

}  // namespace canopy::render
