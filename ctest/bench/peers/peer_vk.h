// Small Vulkan helpers of canopy_peers (images with array layers, barriers over layer ranges,
// shader modules, timestamp pairs). The sample host's helpers cover one layer only.
#pragma once

#include <volk.h>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "gpu_helpers.h"
#include "vulkan_host.h"

namespace canopy::peers {

// A 2D image with `layers` array layers: one 2D-array view over all of them (`arrayView`, for
// sampling) and one 2D view per layer (`layerViews`, for attachments). A depth format gets a
// single 2D view in layerViews[0] and arrayView null.
struct LayeredImage {
    VkImage image = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    VkImageView arrayView = VK_NULL_HANDLE;
    std::vector<VkImageView> layerViews;
    VkFormat format = VK_FORMAT_UNDEFINED;
    uint32_t layers = 0;
    VkImageAspectFlags aspect = VK_IMAGE_ASPECT_COLOR_BIT;
};
LayeredImage createLayeredImage(host::VulkanHost& host, VkFormat format, uint32_t width, uint32_t height, uint32_t layers,
                                VkImageUsageFlags usage);
void destroy(host::VulkanHost& host, LayeredImage& image);

// One image barrier (synchronization2) over all layers of `image`.
void layerBarrier(VkCommandBuffer cmd, const LayeredImage& image, VkImageLayout oldLayout, VkImageLayout newLayout,
                  VkPipelineStageFlags2 srcStage, VkAccessFlags2 srcAccess, VkPipelineStageFlags2 dstStage,
                  VkAccessFlags2 dstAccess);

VkShaderModule shaderModule(VkDevice device, const uint32_t* code, size_t bytes);

// test::createSetAndLayout (the shape of every pipeline of canopy_peers), throwing on failure.
using test::SetAndLayout;
using test::destroy;
SetAndLayout createSetAndLayout(VkDevice device, const std::vector<VkDescriptorSetLayoutBinding>& bindings,
                                VkShaderStageFlags pushStages, uint32_t pushBytes);
// Points `binding` of `set` at an image (SHADER_READ_ONLY_OPTIMAL) or a whole buffer. Only while no
// submitted work uses the set.
void writeImage(VkDevice device, VkDescriptorSet set, uint32_t binding, VkSampler sampler, VkImageView view);
void writeBuffer(VkDevice device, VkDescriptorSet set, uint32_t binding, VkBuffer buffer);

// Two timestamps around recorded work; nanoseconds (timestampPeriod applied) after the fence.
class TimestampPair {
public:
    explicit TimestampPair(host::VulkanHost& host);
    ~TimestampPair();
    TimestampPair(const TimestampPair&) = delete;
    TimestampPair& operator=(const TimestampPair&) = delete;
    void begin(VkCommandBuffer cmd) const;  // resets the pool and writes the first stamp
    void end(VkCommandBuffer cmd) const;
    double nanoseconds() const;             // -1 when the results are not available

private:
    host::VulkanHost& host_;
    VkQueryPool pool_ = VK_NULL_HANDLE;
};

}  // namespace canopy::peers
