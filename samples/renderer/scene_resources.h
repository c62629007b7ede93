// The scene's GPU resources, made once per scene: the vertex buffer (in the plan's vertex layout:
// 32 bytes, 56 with baked ambient, 80 with normal maps, 88 with COLOR_0), the index buffer, the instance records (96
// bytes each, the only part that grows with the instance count), the base colour textures (sRGB) and
// normal maps (UNORM) with a 1x1 white stand-in for untextured draws, their sampler and one
// descriptor set per pair of textures a draw uses (set 0).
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

    // Binds the vertices (binding 0), the instance records (binding 1) and the indices.
    void bindGeometry(VkCommandBuffer cmd) const;
    VkBuffer instanceBuffer() const { return instances_.buffer; }  // what binding 1 gets from bindGeometry
    // The records in the instance buffer (host-visible and mapped; PackedScene::instances points here).
    const InstanceRecord* instanceRecords() const { return static_cast<const InstanceRecord*>(instances_.mapped); }
    // Rewrites the baked ambient of every vertex from `scene` (same primitives as at creation, e.g.
    // re-baked at a pose of the wind). Only between frames (the buffer is host-visible and the host
    // waits for each frame); false when the vertices carry no baked ambient (created unbaked).
    bool updateBakedAmbient(const scene::Scene& scene, const PackedScene& packed, uint32_t vertexStride);
    // Set 0 for a draw: its base colour and normal map (the white stand-in where it has none).
    VkDescriptorSet textureSet(const Draw& draw) const;

private:
    struct Texture {
        host::HostImage image;
        VkDeviceSize stagingOffset;
    };
    void createGeometry(const scene::Scene& scene, const PackedScene& packed, uint32_t vertexStride, FeatureReport* report);
    void createTextures(const scene::Scene& scene, FeatureReport* report);
    void createTextureSets(const PackedScene& packed, VkDescriptorSetLayout layout);
    uint32_t slotOf(int sceneTexture, bool linear) const;
    void recordUploads(VkCommandBuffer cmd) const;

    DeviceObjects objects_;
    host::HostBuffer vertices_, indices_, instances_;
    // Kept for the scene's life (a host streaming textures in would reuse it).
    host::HostBuffer staging_;
    struct TextureSlot {
        int sceneTexture = -1;  // -1 = the white stand-in
        bool linear = false;    // UNORM (a normal map) rather than sRGB (a base colour)
    };
    std::vector<TextureSlot> slots_;  // slot 0 = white stand-in, then the used textures in their formats
    std::vector<Texture> textures_;   // per slot
    VkSampler sampler_ = VK_NULL_HANDLE;
    struct TextureSet {
        int baseColor = -1, normalMap = -1;  // scene texture indices
        VkDescriptorSet set = VK_NULL_HANDLE;
    };
    std::vector<TextureSet> sets_;  // [0] = no texture at all
};

}  // namespace canopy::render
