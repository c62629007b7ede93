// The scene's GPU resources, made once per scene: the vertex buffer (in the plan's vertex layout:
// 32 bytes, or 56 with baked ambient), the index buffer, the base colour textures (sRGB) with a 1x1
// white stand-in for untextured draws, their sampler and one descriptor set per texture (set 0).
// What changes per frame lives elsewhere (main_pass.h's FrameState, the light stage's maps).
#pragma once

#include <canopy/scene.h>

#include <vector>

#include "device_objects.h"
#include "frame_plan.h"
#include "scene_geometry.h"

namespace canopy::render {

class SceneResources {
public:
    // Uploads everything (one submission on the host's queue) and adds the resources to `report`.
    SceneResources(host::VulkanHost& host, const scene::Scene& scene, const PackedScene& packed, const FramePlan& plan,
                   VkDescriptorSetLayout textureSetLayout, FeatureReport* report);

    void bindGeometry(VkCommandBuffer cmd) const;
    // Rewrites the baked ambient of every vertex from `scene` (same primitives as at creation, e.g.
    // re-baked at a pose of the wind). Only between frames (the buffer is host-visible and the host
    // waits for each frame); false when the vertices carry no baked ambient (created unbaked).
    bool updateBakedAmbient(const scene::Scene& scene, const PackedScene& packed, uint32_t vertexStride);
    // Set 0 for a draw: its texture's set, or the white stand-in's for untextured draws.
    VkDescriptorSet textureSet(int sceneTexture) const;

private:
    struct Texture {
        host::HostImage image;
        VkDeviceSize stagingOffset;
    };
    void createGeometry(const PackedScene& packed, uint32_t vertexStride, FeatureReport* report);
    void createTextures(const scene::Scene& scene, FeatureReport* report);
    void createTextureSets(VkDescriptorSetLayout layout);
    void recordUploads(VkCommandBuffer cmd) const;

    DeviceObjects objects_;
    host::HostBuffer vertices_, indices_;
    // Kept for the scene's life (a host streaming textures in would reuse it).
    host::HostBuffer staging_;
    std::vector<int> sceneTextureOfSlot_;  // slot 0 = white stand-in (-1), then the used textures
    std::vector<Texture> textures_;
    VkSampler sampler_ = VK_NULL_HANDLE;
    std::vector<VkDescriptorSet> sets_;
};

}  // namespace canopy::render
