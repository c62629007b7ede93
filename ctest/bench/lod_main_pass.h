// canopy_bench_lod's main pass (measurement only, until the sample renderer draws instanced forests):
// one tree asset drawn once per instance with the instance's level (an index prefix of the
// leaf-ordered mesh, its leaves grown about their centres in the vertex stage), depth-tested, shaded
// with the cascaded light map through glsl/canopy_cascades.glsl (lod_main.vert / lod_main.frag).
// GPU time from timestamps around the rendering; the colour image can be read back.
#pragma once

#include <canopy/canopy.h>
#include <canopy/scene.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <vector>

#include "gpu_helpers.h"
#include "vulkan_host.h"

namespace canopy::bench {

struct MainDraw {
    const float* transform = nullptr;  // 12 floats, object -> world rows
    uint32_t indexCount = 0;           // prefix of the mesh's indices
    float leafGrowth = 1.f;
};

class LodMainPass {
public:
    // `geometry`: the asset's foliage (its triangles in leaf order); `extent`: the image.
    LodMainPass(host::VulkanHost& host, const scene::CanopyGeometry& geometry, VkExtent2D extent);
    ~LodMainPass();
    LodMainPass(const LodMainPass&) = delete;
    LodMainPass& operator=(const LodMainPass&) = delete;
    bool ok() const { return pipeline_ != VK_NULL_HANDLE; }

    // Renders `draws` seen through `viewProj`, lit along `lightDirection` (the way light travels)
    // from the cascaded map of `cascades` (in a shader-readable layout). Returns the GPU time in ms
    // (negative on failure).
    double render(const glm::mat4& viewProj, const std::vector<MainDraw>& draws, const LightCascadesInfo& cascades,
                  const glm::vec3& lightDirection);
    // The last image, RGBA8, rows top first.
    std::vector<uint8_t> readColor();
    VkExtent2D extent() const { return extent_; }

private:
    host::VulkanHost& host_;
    VkExtent2D extent_;
    float transparency_ = 0.3f;
    host::HostImage color_{}, depth_{};
    host::HostBuffer vertices_{}, indices_{}, block_{};
    test::SetAndLayout sets_;
    VkPipeline pipeline_ = VK_NULL_HANDLE;
    VkQueryPool queries_ = VK_NULL_HANDLE;
};

}  // namespace canopy::bench
