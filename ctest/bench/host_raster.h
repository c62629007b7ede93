// Host-side raster passes over the foliage stream of Canopy's light pass (canopy_bench_light,
// canopy_lights_figures): the plain depth-only shadow pass Canopy is measured against (D32, depth
// LESS + write, alpha-tested when the foliage has masks, no fragment stage otherwise) and host
// replicas of Canopy's pass with other formats or blend states. Same 32-byte vertex stream
// (canopy_layouts.h PackedVertex), timed with GPU timestamps around the rendering.
#pragma once

#include <canopy/canopy_layouts.h>
#include <canopy/scene.h>

#include <cstdint>
#include <utility>
#include <vector>

#include "bench_common.h"
#include "gpu_helpers.h"

namespace canopy::bench {

// One host-side raster configuration.
struct RasterConfig {
    const char* name;
    VkFormat colour = VK_FORMAT_UNDEFINED;   // none when UNDEFINED
    bool blend = true;                       // MIN on colour, ADD on alpha (Canopy's ops)
    VkFormat depth = VK_FORMAT_UNDEFINED;    // none when UNDEFINED
    VkCompareOp depthCompare = VK_COMPARE_OP_LESS;
    bool positionOnly = false;               // vertex input: position alone
    bool colourShader = true;                // false: depth-only (no fragment stage without masks)
    VkColorComponentFlags writeMask = 0;     // 0 = every channel of the format
    VkFormat countFormat = VK_FORMAT_UNDEFINED;  // a second target, blend ADD (the count split off)
};

// The depth-only shadow pass: position only and no fragment stage without masks; with masks the
// alpha test (bench_depth.frag).
extern const RasterConfig kDepthPass;

// Everything the host-side passes need: vertex/index buffers, mask array, pipelines, targets.
class HostPasses {
public:
    HostPasses(host::VulkanHost& h, const Foliage& foliage, bool masks);
    ~HostPasses();
    HostPasses(const HostPasses&) = delete;
    HostPasses& operator=(const HostPasses&) = delete;

    // New map size: targets are recreated on demand.
    void setMapSize(uint32_t size);

    // Records and submits one raster pass of `config` with the light matrix; returns its GPU time
    // in ns (timestamps around the rendering scope, as Canopy's pass has them), or -1 on failure.
    // With `fragments` non-null, an occlusion query around the draw counts the samples that pass.
    double run(const RasterConfig& config, const float worldToLight[16], float opacity, uint64_t* fragments = nullptr);
    // The same with one rendering per matrix in one submission, between one pair of timestamps (a
    // spot shadow map: one; a cube shadow map: its six faces). Every rendering clears and fills the
    // same size x size target: the raster work of a layered map, not its memory.
    double runLayers(const RasterConfig& config, const std::vector<const float*>& worldToLight, float opacity,
                     uint64_t* fragments = nullptr);

private:
    void recordRendering(VkCommandBuffer cmd, VkPipeline pipeline, host::HostImage* colour, host::HostImage* depth,
                         host::HostImage* count, const float worldToLight[16], float opacity);
    void createMaskArray(const scene::CanopyGeometry& g);
    void createLayout();
    VkShaderModule module(const uint32_t* code, size_t words);
    VkPipeline pipelineFor(const RasterConfig& config);
    host::HostImage* target(VkFormat format, VkImageAspectFlags aspect);
    void destroyTargets();

    host::VulkanHost& host_;
    bool masks_;
    uint32_t size_ = 0;
    host::HostBuffer vertexBuffer_, indexBuffer_;
    uint32_t indexCount_ = 0;
    host::HostImage maskImage_;
    VkImageView maskArrayView_ = VK_NULL_HANDLE;
    VkSampler maskSampler_ = VK_NULL_HANDLE;
    test::SetAndLayout set_;
    VkQueryPool timestamps_ = VK_NULL_HANDLE, occlusion_ = VK_NULL_HANDLE;
    std::vector<std::pair<const RasterConfig*, VkPipeline>> pipelines_;
    std::vector<std::pair<VkFormat, host::HostImage>> targets_;
};

// A synthetic leaf-shaped mask (an ellipse touching the quad's edges), one layer, on every leaf.
void addSyntheticMask(scene::CanopyGeometry* g);

// Mean opacity of the foliage (for the position-only variant's constant opacity).
float meanOpacity(const scene::CanopyGeometry& g);

}  // namespace canopy::bench
