#include "peer_vk.h"

#include <stdexcept>

namespace canopy::peers {

LayeredImage createLayeredImage(host::VulkanHost& host, VkFormat format, uint32_t width, uint32_t height, uint32_t layers,
                                VkImageUsageFlags usage) {
    const VkDevice device = host.device();
    LayeredImage out;
    out.format = format;
    out.layers = layers;
    out.aspect = format == VK_FORMAT_D32_SFLOAT ? VK_IMAGE_ASPECT_DEPTH_BIT : VK_IMAGE_ASPECT_COLOR_BIT;
    const VkImageCreateInfo info{.sType = VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO, .imageType = VK_IMAGE_TYPE_2D, .format = format,
                                 .extent = {width, height, 1}, .mipLevels = 1, .arrayLayers = layers,
                                 .samples = VK_SAMPLE_COUNT_1_BIT, .tiling = VK_IMAGE_TILING_OPTIMAL, .usage = usage};
    if (vkCreateImage(device, &info, nullptr, &out.image) != VK_SUCCESS) throw std::runtime_error("vkCreateImage failed");
    VkMemoryRequirements req{};
    vkGetImageMemoryRequirements(device, out.image, &req);
    const VkMemoryAllocateInfo mai{.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO, .allocationSize = req.size,
                                   .memoryTypeIndex = host.memoryType(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT)};
    if (vkAllocateMemory(device, &mai, nullptr, &out.memory) != VK_SUCCESS) throw std::runtime_error("vkAllocateMemory failed");
    vkBindImageMemory(device, out.image, out.memory, 0);
    VkImageViewCreateInfo vi{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    vi.image = out.image;
    vi.format = format;
    if (out.aspect == VK_IMAGE_ASPECT_COLOR_BIT) {
        vi.viewType = VK_IMAGE_VIEW_TYPE_2D_ARRAY;
        vi.subresourceRange = {out.aspect, 0, 1, 0, layers};
        if (vkCreateImageView(device, &vi, nullptr, &out.arrayView) != VK_SUCCESS)
            throw std::runtime_error("vkCreateImageView failed");
    }
    for (uint32_t l = 0; l < layers; ++l) {
        vi.viewType = VK_IMAGE_VIEW_TYPE_2D;
        vi.subresourceRange = {out.aspect, 0, 1, l, 1};
        VkImageView view = VK_NULL_HANDLE;
        if (vkCreateImageView(device, &vi, nullptr, &view) != VK_SUCCESS) throw std::runtime_error("vkCreateImageView failed");
        out.layerViews.push_back(view);
    }
    return out;
}

void destroy(host::VulkanHost& host, LayeredImage& image) {
    const VkDevice device = host.device();
    for (VkImageView v : image.layerViews) vkDestroyImageView(device, v, nullptr);
    if (image.arrayView) vkDestroyImageView(device, image.arrayView, nullptr);
    if (image.image) vkDestroyImage(device, image.image, nullptr);
    if (image.memory) vkFreeMemory(device, image.memory, nullptr);
    image = {};
}

void layerBarrier(VkCommandBuffer cmd, const LayeredImage& image, VkImageLayout oldLayout, VkImageLayout newLayout,
                  VkPipelineStageFlags2 srcStage, VkAccessFlags2 srcAccess, VkPipelineStageFlags2 dstStage,
                  VkAccessFlags2 dstAccess) {
    host::layoutBarrier(cmd, image.image, {image.aspect, 0, 1, 0, image.layers}, oldLayout, newLayout, srcStage, srcAccess,
                        dstStage, dstAccess);
}

VkShaderModule shaderModule(VkDevice device, const uint32_t* code, size_t bytes) {
    VkShaderModuleCreateInfo mi{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    mi.codeSize = bytes;
    mi.pCode = code;
    VkShaderModule m = VK_NULL_HANDLE;
    if (vkCreateShaderModule(device, &mi, nullptr, &m) != VK_SUCCESS) throw std::runtime_error("vkCreateShaderModule failed");
    return m;
}

SetAndLayout createSetAndLayout(VkDevice device, const std::vector<VkDescriptorSetLayoutBinding>& bindings,
                                VkShaderStageFlags pushStages, uint32_t pushBytes) {
    SetAndLayout s;
    if (test::createSetAndLayout(device, bindings, pushStages, pushBytes, &s) != VK_SUCCESS) {
        destroy(device, s);
        throw std::runtime_error("descriptor set or pipeline layout creation failed");
    }
    return s;
}

namespace {
void writeDescriptor(VkDevice device, VkDescriptorSet set, uint32_t binding, VkDescriptorType type,
                     const VkDescriptorImageInfo* image, const VkDescriptorBufferInfo* buffer) {
    const VkWriteDescriptorSet write{.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, .dstSet = set, .dstBinding = binding,
                                     .descriptorCount = 1, .descriptorType = type, .pImageInfo = image, .pBufferInfo = buffer};
    vkUpdateDescriptorSets(device, 1, &write, 0, nullptr);
}
}  // namespace

void writeImage(VkDevice device, VkDescriptorSet set, uint32_t binding, VkSampler sampler, VkImageView view) {
    const VkDescriptorImageInfo image{sampler, view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
    writeDescriptor(device, set, binding, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, &image, nullptr);
}

void writeBuffer(VkDevice device, VkDescriptorSet set, uint32_t binding, VkBuffer buffer) {
    const VkDescriptorBufferInfo info{buffer, 0, VK_WHOLE_SIZE};
    writeDescriptor(device, set, binding, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, nullptr, &info);
}

TimestampPair::TimestampPair(host::VulkanHost& host) : host_(host) {
    VkQueryPoolCreateInfo qi{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
    qi.queryType = VK_QUERY_TYPE_TIMESTAMP;
    qi.queryCount = 2;
    if (vkCreateQueryPool(host.device(), &qi, nullptr, &pool_) != VK_SUCCESS)
        throw std::runtime_error("vkCreateQueryPool failed");
}

TimestampPair::~TimestampPair() { vkDestroyQueryPool(host_.device(), pool_, nullptr); }

void TimestampPair::begin(VkCommandBuffer cmd) const {
    vkCmdResetQueryPool(cmd, pool_, 0, 2);
    vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, pool_, 0);
}

void TimestampPair::end(VkCommandBuffer cmd) const {
    vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, pool_, 1);
}

double TimestampPair::nanoseconds() const {
    uint64_t stamps[2] = {};
    if (vkGetQueryPoolResults(host_.device(), pool_, 0, 2, sizeof stamps, stamps, 8, VK_QUERY_RESULT_64_BIT) != VK_SUCCESS)
        return -1.0;
    return double(stamps[1] - stamps[0]) * double(host_.properties().limits.timestampPeriod);
}

}  // namespace canopy::peers
