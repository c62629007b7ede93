#include "device_objects.h"

#include <algorithm>
#include <stdexcept>

namespace canopy::render {

void check(VkResult result, const char* what) {
    if (result != VK_SUCCESS)
        throw std::runtime_error(std::string(what) + " failed (VkResult " + std::to_string(result) + ")");
}

DeviceObjects::~DeviceObjects() {
    for (auto it = destroyers_.rbegin(); it != destroyers_.rend(); ++it) (*it)();
}

host::HostBuffer DeviceObjects::buffer(VkDeviceSize size, VkBufferUsageFlags usage) {
    host::HostBuffer b = host_.createBuffer(std::max<VkDeviceSize>(size, 16), usage, true);
    add([this, b]() mutable { host_.destroy(b); });
    return b;
}

host::HostImage DeviceObjects::image(VkFormat format, VkExtent2D extent, VkImageUsageFlags usage, VkImageAspectFlags aspect,
                                     uint32_t layers, bool arrayView) {
    host::HostImage img = host_.createImage(format, extent, usage, aspect, layers, arrayView);
    add([this, img]() mutable { host_.destroy(img); });
    return img;
}

VkImageView DeviceObjects::layerView(const host::HostImage& image, VkImageAspectFlags aspect, uint32_t layer) {
    const VkImageViewCreateInfo info{.sType = VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO, .image = image.image,
                                     .viewType = VK_IMAGE_VIEW_TYPE_2D, .format = image.format,
                                     .subresourceRange = {aspect, 0, 1, layer, 1}};
    VkImageView view = VK_NULL_HANDLE;
    check(vkCreateImageView(device(), &info, nullptr, &view), "vkCreateImageView (layer)");
    add([this, view] { vkDestroyImageView(device(), view, nullptr); });
    return view;
}

VkShaderModule DeviceObjects::shader(const uint32_t* code, size_t bytes) {
    const VkShaderModuleCreateInfo info{.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO, .codeSize = bytes, .pCode = code};
    VkShaderModule module = VK_NULL_HANDLE;
    check(vkCreateShaderModule(device(), &info, nullptr, &module), "vkCreateShaderModule");
    add([this, module] { vkDestroyShaderModule(device(), module, nullptr); });
    return module;
}

VkSampler DeviceObjects::sampler(const VkSamplerCreateInfo& info) {
    VkSampler sampler = VK_NULL_HANDLE;
    check(vkCreateSampler(device(), &info, nullptr, &sampler), "vkCreateSampler");
    add([this, sampler] { vkDestroySampler(device(), sampler, nullptr); });
    return sampler;
}

VkDescriptorSetLayout DeviceObjects::setLayout(const std::vector<VkDescriptorSetLayoutBinding>& bindings) {
    const VkDescriptorSetLayoutCreateInfo info{.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO,
                                               .bindingCount = uint32_t(bindings.size()), .pBindings = bindings.data()};
    VkDescriptorSetLayout layout = VK_NULL_HANDLE;
    check(vkCreateDescriptorSetLayout(device(), &info, nullptr, &layout), "vkCreateDescriptorSetLayout");
    add([this, layout] { vkDestroyDescriptorSetLayout(device(), layout, nullptr); });
    return layout;
}

VkPipelineLayout DeviceObjects::pipelineLayout(const std::vector<VkDescriptorSetLayout>& sets, const VkPushConstantRange& push) {
    const VkPipelineLayoutCreateInfo info{.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO,
                                          .setLayoutCount = uint32_t(sets.size()), .pSetLayouts = sets.data(),
                                          .pushConstantRangeCount = 1, .pPushConstantRanges = &push};
    VkPipelineLayout layout = VK_NULL_HANDLE;
    check(vkCreatePipelineLayout(device(), &info, nullptr, &layout), "vkCreatePipelineLayout");
    add([this, layout] { vkDestroyPipelineLayout(device(), layout, nullptr); });
    return layout;
}

VkDescriptorPool DeviceObjects::descriptorPool(uint32_t maxSets, const std::vector<VkDescriptorPoolSize>& sizes) {
    const VkDescriptorPoolCreateInfo info{.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO, .maxSets = maxSets,
                                          .poolSizeCount = uint32_t(sizes.size()), .pPoolSizes = sizes.data()};
    VkDescriptorPool pool = VK_NULL_HANDLE;
    check(vkCreateDescriptorPool(device(), &info, nullptr, &pool), "vkCreateDescriptorPool");
    add([this, pool] { vkDestroyDescriptorPool(device(), pool, nullptr); });
    return pool;
}

std::vector<VkDescriptorSet> DeviceObjects::allocateSets(VkDescriptorPool pool, const std::vector<VkDescriptorSetLayout>& layouts) {
    const VkDescriptorSetAllocateInfo info{.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO, .descriptorPool = pool,
                                           .descriptorSetCount = uint32_t(layouts.size()), .pSetLayouts = layouts.data()};
    std::vector<VkDescriptorSet> sets(layouts.size());
    check(vkAllocateDescriptorSets(device(), &info, sets.data()), "vkAllocateDescriptorSets");
    return sets;  // freed with the pool
}

VkPipeline DeviceObjects::adopt(VkPipeline pipeline) {
    add([this, pipeline] { vkDestroyPipeline(device(), pipeline, nullptr); });
    return pipeline;
}

VkQueryPool DeviceObjects::timestampPool(uint32_t count) {
    const VkQueryPoolCreateInfo info{.sType = VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO, .queryType = VK_QUERY_TYPE_TIMESTAMP,
                                     .queryCount = count};
    VkQueryPool pool = VK_NULL_HANDLE;
    check(vkCreateQueryPool(device(), &info, nullptr, &pool), "vkCreateQueryPool");
    add([this, pool] { vkDestroyQueryPool(device(), pool, nullptr); });
    return pool;
}

uint64_t deviceBytes(VkDevice device, const host::HostBuffer& buffer) {
    VkMemoryRequirements req{};
    vkGetBufferMemoryRequirements(device, buffer.buffer, &req);
    return uint64_t(req.size);
}

uint64_t deviceBytes(VkDevice device, const host::HostImage& image) {
    VkMemoryRequirements req{};
    vkGetImageMemoryRequirements(device, image.image, &req);
    return uint64_t(req.size);
}

}  // namespace canopy::render
