// Ownership of the renderer's Vulkan objects: each part (scene resources, pipelines, light stage,
// main pass, readback) keeps the objects it made in one DeviceObjects, destroyed in reverse
// creation order with the part. Creation failures throw std::runtime_error naming the call; the
// SceneRenderer turns them into its `error` string (nothing throws across its API).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "vulkan_host.h"

namespace canopy::render {

void check(VkResult result, const char* what);

class DeviceObjects {
public:
    explicit DeviceObjects(host::VulkanHost& host) : host_(host) {}
    ~DeviceObjects();
    DeviceObjects(const DeviceObjects&) = delete;
    DeviceObjects& operator=(const DeviceObjects&) = delete;

    host::VulkanHost& host() const { return host_; }
    VkDevice device() const { return host_.device(); }

    host::HostBuffer buffer(VkDeviceSize size, VkBufferUsageFlags usage);  // host-visible, mapped
    host::HostImage image(VkFormat format, VkExtent2D extent, VkImageUsageFlags usage, VkImageAspectFlags aspect,
                          uint32_t layers = 1, bool arrayView = false);
    // A view of one layer of a layered image (a render target per cascade).
    VkImageView layerView(const host::HostImage& image, VkImageAspectFlags aspect, uint32_t layer);
    VkShaderModule shader(const uint32_t* code, size_t bytes);
    VkSampler sampler(const VkSamplerCreateInfo& info);
    VkDescriptorSetLayout setLayout(const std::vector<VkDescriptorSetLayoutBinding>& bindings);
    VkPipelineLayout pipelineLayout(const std::vector<VkDescriptorSetLayout>& sets, const VkPushConstantRange& push);
    VkDescriptorPool descriptorPool(uint32_t maxSets, const std::vector<VkDescriptorPoolSize>& sizes);
    std::vector<VkDescriptorSet> allocateSets(VkDescriptorPool pool, const std::vector<VkDescriptorSetLayout>& layouts);
    VkPipeline adopt(VkPipeline pipeline);
    VkQueryPool timestampPool(uint32_t count);
    // Anything else: `destroy` runs with the others, in reverse order.
    void add(std::function<void()> destroy) { destroyers_.push_back(std::move(destroy)); }

private:
    host::VulkanHost& host_;
    std::vector<std::function<void()>> destroyers_;
};

// Device memory of a buffer / image as vkGet*MemoryRequirements reports it (the FeatureReport's bytes).
uint64_t deviceBytes(VkDevice device, const host::HostBuffer& buffer);
uint64_t deviceBytes(VkDevice device, const host::HostImage& image);

}  // namespace canopy::render
