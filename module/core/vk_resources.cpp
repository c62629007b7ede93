// Buffers, images, barriers and shader modules owned by Canopy. Every allocation goes through the
// host's VkAllocationCallbacks; failures come back as Results and leave nothing half-made.
#include <canopy/canopy_layouts.h>

#include <iterator>

#include "context_internal.h"

#include <cstdio>
#include <cstring>

namespace canopy {

namespace {

VkMemoryPropertyFlags wantedProperties(MemoryKind kind) {
    switch (kind) {
        case MemoryKind::DeviceLocal: return VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
        case MemoryKind::HostUpload: return VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
        case MemoryKind::HostReadback:
            return VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
    }
    return 0;
}

bool findMemoryType(const Context* context, uint32_t typeBits, MemoryKind kind, uint32_t* outIndex) {
    const VkMemoryPropertyFlags want = wantedProperties(kind);
    const VkPhysicalDeviceMemoryProperties& mp = context->memoryProperties;
    // Readback prefers cached memory; fall back to any type with the required flags.
    if (kind == MemoryKind::HostReadback) {
        for (uint32_t i = 0; i < mp.memoryTypeCount; ++i) {
            const VkMemoryPropertyFlags flags = mp.memoryTypes[i].propertyFlags;
            if ((typeBits & (1u << i)) && (flags & want) == want && (flags & VK_MEMORY_PROPERTY_HOST_CACHED_BIT)) {
                *outIndex = i;
                return true;
            }
        }
    }
    for (uint32_t i = 0; i < mp.memoryTypeCount; ++i) {
        if ((typeBits & (1u << i)) && (mp.memoryTypes[i].propertyFlags & want) == want) {
            *outIndex = i;
            return true;
        }
    }
    return false;
}

Result allocateMemory(const Context* context, const VkMemoryRequirements& req, MemoryKind kind, const char* name,
                      VkDeviceMemory* outMemory) {
    uint32_t typeIndex = 0;
    if (!findMemoryType(context, req.memoryTypeBits, kind, &typeIndex)) {
        context->message(MessageSeverity::Error, "no memory type fits %s", name);
        return Result::OutOfDeviceMemory;
    }
    VkMemoryAllocateInfo info{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    info.allocationSize = req.size;
    info.memoryTypeIndex = typeIndex;
    const VkResult vr = context->vk.vkAllocateMemory(context->device(), &info, context->allocator(), outMemory);
    if (vr != VK_SUCCESS) {
        *outMemory = VK_NULL_HANDLE;
        context->message(MessageSeverity::Error, "vkAllocateMemory of %llu bytes for %s failed (VkResult %d)",
                         static_cast<unsigned long long>(req.size), name, int(vr));
        return vr == VK_ERROR_OUT_OF_HOST_MEMORY ? Result::OutOfHostMemory : Result::OutOfDeviceMemory;
    }
    return Result::Success;
}

VkImageCreateInfo imageInfo(VkFormat format, VkExtent2D extent, uint32_t layers, VkImageUsageFlags usage) {
    return {.sType = VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO, .imageType = VK_IMAGE_TYPE_2D, .format = format,
            .extent = {extent.width, extent.height, 1}, .mipLevels = 1, .arrayLayers = layers,
            .samples = VK_SAMPLE_COUNT_1_BIT, .tiling = VK_IMAGE_TILING_OPTIMAL, .usage = usage,
            .sharingMode = VK_SHARING_MODE_EXCLUSIVE, .initialLayout = VK_IMAGE_LAYOUT_UNDEFINED};
}

// The one failure path of every vkCreate*/vkAllocate*/vkBind*/vkMap* call here: on failure the
// handle is cleared (so the caller's destroy skips it) and the failure is reported naming `what`.
template <typename Handle>
Result checked(const Context* context, VkResult vr, Handle* handle, const char* what) noexcept {
    if (vr == VK_SUCCESS) return Result::Success;
    if (handle) *handle = VK_NULL_HANDLE;
    return vulkanFailure(context, vr, what);
}

Result checked(const Context* context, VkResult vr, const char* what) noexcept {
    return checked<VkBuffer>(context, vr, nullptr, what);
}

VkMemoryRequirements requirementsOf(const Context* context, VkBuffer buffer) noexcept {
    VkMemoryRequirements req{};
    context->vk.vkGetBufferMemoryRequirements(context->device(), buffer, &req);
    return req;
}
VkMemoryRequirements requirementsOf(const Context* context, VkImage image) noexcept {
    VkMemoryRequirements req{};
    context->vk.vkGetImageMemoryRequirements(context->device(), image, &req);
    return req;
}
VkResult bindMemory(const Context* context, VkBuffer buffer, VkDeviceMemory memory) noexcept {
    return context->vk.vkBindBufferMemory(context->device(), buffer, memory, 0);
}
VkResult bindMemory(const Context* context, VkImage image, VkDeviceMemory memory) noexcept {
    return context->vk.vkBindImageMemory(context->device(), image, memory, 0);
}

// Allocates memory that fits `handle` (a VkBuffer or a VkImage) and binds it there.
template <typename Handle>
Result allocateAndBind(const Context* context, Handle handle, MemoryKind kind, const char* name,
                       VkDeviceMemory* outMemory) noexcept {
    const Result r = allocateMemory(context, requirementsOf(context, handle), kind, name, outMemory);
    return r == Result::Success ? checked(context, bindMemory(context, handle, *outMemory), name) : r;
}

}  // namespace

VkDeviceSize bufferMemorySize(const Context* context, VkDeviceSize size, VkBufferUsageFlags usage) noexcept {
    VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    info.size = size;
    info.usage = usage;
    VkBuffer buffer = VK_NULL_HANDLE;
    if (context->vk.vkCreateBuffer(context->device(), &info, context->allocator(), &buffer) != VK_SUCCESS) return size;
    VkMemoryRequirements req{};
    context->vk.vkGetBufferMemoryRequirements(context->device(), buffer, &req);
    context->vk.vkDestroyBuffer(context->device(), buffer, context->allocator());
    return req.size;
}

VkDeviceSize imageMemorySize(const Context* context, VkFormat format, VkExtent2D extent, uint32_t layers,
                             VkImageUsageFlags usage) noexcept {
    const VkImageCreateInfo info = imageInfo(format, extent, layers, usage);
    VkImage image = VK_NULL_HANDLE;
    if (context->vk.vkCreateImage(context->device(), &info, context->allocator(), &image) != VK_SUCCESS) return 0;
    VkMemoryRequirements req{};
    context->vk.vkGetImageMemoryRequirements(context->device(), image, &req);
    context->vk.vkDestroyImage(context->device(), image, context->allocator());
    return req.size;
}

void addMemoryEntry(MemoryReport* report, const char* name, VkDeviceSize bytes, bool hostVisible) noexcept {
    if (!report || report->count >= MemoryReport::kMaxEntries) return;
    report->entries[report->count++] = {name, bytes, hostVisible};
    report->totalBytes += bytes;
}

Result createBuffer(const Context* context, VkDeviceSize size, VkBufferUsageFlags usage, MemoryKind kind,
                    const char* name, Buffer* out) noexcept {
    *out = {};
    VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    info.size = size;
    info.usage = usage;
    info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    const VkDevice device = context->device();
    Result r = checked(context, context->vk.vkCreateBuffer(device, &info, context->allocator(), &out->buffer),
                       &out->buffer, name);
    if (r == Result::Success) r = allocateAndBind(context, out->buffer, kind, name, &out->memory);
    if (r == Result::Success && kind != MemoryKind::DeviceLocal)
        r = checked(context, context->vk.vkMapMemory(device, out->memory, 0, VK_WHOLE_SIZE, 0, &out->mapped), name);
    if (r != Result::Success) {
        destroyBuffer(context, out);
        return r;
    }
    out->size = size;
    return Result::Success;
}

void destroyBuffer(const Context* context, Buffer* buffer) noexcept {
    if (buffer->buffer) context->vk.vkDestroyBuffer(context->device(), buffer->buffer, context->allocator());
    if (buffer->memory) context->vk.vkFreeMemory(context->device(), buffer->memory, context->allocator());
    *buffer = {};
}

Result createImage(const Context* context, VkFormat format, VkExtent2D extent, uint32_t layers,
                   VkImageUsageFlags usage, VkImageAspectFlags aspect, const char* name, Image* out) noexcept {
    *out = {};
    const VkImageCreateInfo info = imageInfo(format, extent, layers, usage);
    const VkDevice device = context->device();
    Result r = checked(context, context->vk.vkCreateImage(device, &info, context->allocator(), &out->image),
                       &out->image, name);
    if (r == Result::Success) r = allocateAndBind(context, out->image, MemoryKind::DeviceLocal, name, &out->memory);
    if (r == Result::Success) {
        const VkImageViewCreateInfo view{.sType = VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO, .image = out->image,
                                         .viewType = layers > 1 ? VK_IMAGE_VIEW_TYPE_2D_ARRAY : VK_IMAGE_VIEW_TYPE_2D,
                                         .format = format, .subresourceRange = {aspect, 0, 1, 0, layers}};
        r = checked(context, context->vk.vkCreateImageView(device, &view, context->allocator(), &out->view),
                    &out->view, name);
    }
    if (r != Result::Success) {
        destroyImage(context, out);
        return r;
    }
    out->format = format;
    out->extent = extent;
    out->layers = layers;
    out->layout = VK_IMAGE_LAYOUT_UNDEFINED;
    return Result::Success;
}

void destroyImage(const Context* context, Image* image) noexcept {
    if (image->view) context->vk.vkDestroyImageView(context->device(), image->view, context->allocator());
    if (image->image) context->vk.vkDestroyImage(context->device(), image->image, context->allocator());
    if (image->memory) context->vk.vkFreeMemory(context->device(), image->memory, context->allocator());
    *image = {};
}

namespace {
// Submits one memory and/or one image barrier (null: none) through synchronization2.
void pipelineBarrier(const Context* context, VkCommandBuffer cmd, const VkMemoryBarrier2* memory,
                     const VkImageMemoryBarrier2* image) noexcept {
    const VkDependencyInfo dependency{.sType = VK_STRUCTURE_TYPE_DEPENDENCY_INFO, .memoryBarrierCount = memory ? 1u : 0u,
                                      .pMemoryBarriers = memory, .imageMemoryBarrierCount = image ? 1u : 0u,
                                      .pImageMemoryBarriers = image};
    context->vk.vkCmdPipelineBarrier2(cmd, &dependency);
}
}  // namespace

void imageBarrier(const Context* context, VkCommandBuffer cmd, VkImage image, VkImageAspectFlags aspect,
                  VkImageLayout oldLayout, VkImageLayout newLayout, VkPipelineStageFlags2 srcStage,
                  VkAccessFlags2 srcAccess, VkPipelineStageFlags2 dstStage, VkAccessFlags2 dstAccess) noexcept {
    const VkImageMemoryBarrier2 barrier{
        .sType = VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER_2, .srcStageMask = srcStage, .srcAccessMask = srcAccess,
        .dstStageMask = dstStage, .dstAccessMask = dstAccess, .oldLayout = oldLayout, .newLayout = newLayout,
        .srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED, .dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED, .image = image,
        .subresourceRange = {aspect, 0, VK_REMAINING_MIP_LEVELS, 0, VK_REMAINING_ARRAY_LAYERS}};
    pipelineBarrier(context, cmd, nullptr, &barrier);
}

void memoryBarrier(const Context* context, VkCommandBuffer cmd, VkPipelineStageFlags2 srcStage,
                   VkAccessFlags2 srcAccess, VkPipelineStageFlags2 dstStage, VkAccessFlags2 dstAccess) noexcept {
    const VkMemoryBarrier2 barrier{.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER_2, .srcStageMask = srcStage,
                                   .srcAccessMask = srcAccess, .dstStageMask = dstStage, .dstAccessMask = dstAccess};
    pipelineBarrier(context, cmd, &barrier, nullptr);
}

Result createShaderModule(const Context* context, std::span<const uint32_t> spirv, const char* name,
                          VkShaderModule* out) noexcept {
    VkShaderModuleCreateInfo info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    info.codeSize = spirv.size_bytes();
    info.pCode = spirv.data();
    return checked(context, context->vk.vkCreateShaderModule(context->device(), &info, context->allocator(), out), out,
                   name);
}

Result createDescriptorSet(const Context* context, std::span<const VkDescriptorSetLayoutBinding> bindings, const char* name,
                           VkDescriptorSetLayout* outLayout, VkDescriptorPool* outPool, VkDescriptorSet* outSet) noexcept {
    constexpr size_t kMaxBindings = 8;
    if (bindings.size() > kMaxBindings) return Result::InvalidArgument;
    char what[128];
    const VkDevice device = context->device();
    VkDescriptorSetLayoutCreateInfo layoutInfo{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    layoutInfo.bindingCount = uint32_t(bindings.size());
    layoutInfo.pBindings = bindings.data();
    std::snprintf(what, sizeof what, "%s descriptor set layout", name);
    Result r = checked(context, context->vk.vkCreateDescriptorSetLayout(device, &layoutInfo, context->allocator(), outLayout),
                       outLayout, what);
    if (r != Result::Success) return r;
    VkDescriptorPoolSize sizes[kMaxBindings]{};
    for (size_t i = 0; i < bindings.size(); ++i) sizes[i] = {bindings[i].descriptorType, bindings[i].descriptorCount};
    VkDescriptorPoolCreateInfo poolInfo{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    poolInfo.maxSets = 1;
    poolInfo.poolSizeCount = uint32_t(bindings.size());
    poolInfo.pPoolSizes = sizes;
    std::snprintf(what, sizeof what, "%s descriptor pool", name);
    r = checked(context, context->vk.vkCreateDescriptorPool(device, &poolInfo, context->allocator(), outPool), outPool,
                what);
    if (r != Result::Success) return r;
    VkDescriptorSetAllocateInfo allocInfo{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    allocInfo.descriptorPool = *outPool;
    allocInfo.descriptorSetCount = 1;
    allocInfo.pSetLayouts = outLayout;
    std::snprintf(what, sizeof what, "%s descriptor set", name);
    return checked(context, context->vk.vkAllocateDescriptorSets(device, &allocInfo, outSet), outSet, what);
}

Result createPipelineLayout(const Context* context, VkDescriptorSetLayout setLayout, VkShaderStageFlags pushStages,
                            uint32_t pushBytes, const char* name, VkPipelineLayout* out) noexcept {
    const VkPushConstantRange range{pushStages, 0, pushBytes};
    VkPipelineLayoutCreateInfo info{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    info.setLayoutCount = 1;
    info.pSetLayouts = &setLayout;
    info.pushConstantRangeCount = 1;
    info.pPushConstantRanges = &range;
    return checked(context, context->vk.vkCreatePipelineLayout(context->device(), &info, context->allocator(), out), out,
                   name);
}

VkVertexInputAttributeDescription packedVertexAttribute(uint32_t location) noexcept {
    switch (location) {
        case layout::kAttrPosition: return {location, 0, VK_FORMAT_R32G32B32_SFLOAT, layout::kOffsetPosition};
        case layout::kAttrTexcoord: return {location, 0, VK_FORMAT_R32G32_SFLOAT, layout::kOffsetTexcoord};
        case layout::kAttrLeafId: return {location, 0, VK_FORMAT_R32_UINT, layout::kOffsetLeafId};
        case layout::kAttrMaskLayer: return {location, 0, VK_FORMAT_R32_UINT, layout::kOffsetMaskLayer};
        default: return {layout::kAttrOpacity, 0, VK_FORMAT_R32_SFLOAT, layout::kOffsetOpacity};
    }
}

Result createRasterPipeline(const Context* context, const RasterPipelineDesc& desc, VkPipeline* out) noexcept {
    VkPipelineShaderStageCreateInfo stages[2]{};
    stages[0] = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO, nullptr, 0, VK_SHADER_STAGE_VERTEX_BIT,
                 desc.vertexShader, "main", desc.specialization};
    stages[1] = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO, nullptr, 0, VK_SHADER_STAGE_FRAGMENT_BIT,
                 desc.fragmentShader, "main", desc.specialization};

    const VkVertexInputBindingDescription packedBinding{0, layout::kVertexStride, VK_VERTEX_INPUT_RATE_VERTEX};
    VkPipelineVertexInputStateCreateInfo vertexInput{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
    vertexInput.vertexBindingDescriptionCount = desc.bindings.empty() ? 1u : uint32_t(desc.bindings.size());
    vertexInput.pVertexBindingDescriptions = desc.bindings.empty() ? &packedBinding : desc.bindings.data();
    vertexInput.vertexAttributeDescriptionCount = uint32_t(desc.attributes.size());
    vertexInput.pVertexAttributeDescriptions = desc.attributes.data();
    VkPipelineInputAssemblyStateCreateInfo assembly{VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
    assembly.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
    VkPipelineViewportStateCreateInfo viewport{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
    viewport.viewportCount = 1;
    viewport.scissorCount = 1;
    VkPipelineRasterizationStateCreateInfo raster{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
    raster.polygonMode = VK_POLYGON_MODE_FILL;
    raster.cullMode = VK_CULL_MODE_NONE;
    raster.frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;  // glTF front (the bake's views flip y to keep it)
    raster.lineWidth = 1.f;
    VkPipelineMultisampleStateCreateInfo multisample{VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
    multisample.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
    VkPipelineDepthStencilStateCreateInfo depth{VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO};
    depth.depthTestEnable = depth.depthWriteEnable = desc.depthFormat != VK_FORMAT_UNDEFINED ? VK_TRUE : VK_FALSE;
    depth.depthCompareOp = VK_COMPARE_OP_LESS;
    if (desc.stencilIncrement) {
        depth.stencilTestEnable = VK_TRUE;
        depth.front = {VK_STENCIL_OP_KEEP, VK_STENCIL_OP_INCREMENT_AND_CLAMP, VK_STENCIL_OP_KEEP, VK_COMPARE_OP_ALWAYS,
                       0u, 0xFFu, 0u};
        depth.back = depth.front;
    }
    const bool depthStencilState = desc.depthFormat != VK_FORMAT_UNDEFINED || desc.stencilFormat != VK_FORMAT_UNDEFINED;
    VkPipelineColorBlendStateCreateInfo colorBlend{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
    colorBlend.attachmentCount = 1;
    colorBlend.pAttachments = &desc.blend;
    const VkDynamicState dynamicStates[] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR,
                                            VK_DYNAMIC_STATE_VERTEX_INPUT_BINDING_STRIDE};
    VkPipelineDynamicStateCreateInfo dynamic{VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO};
    dynamic.dynamicStateCount = uint32_t(std::size(dynamicStates)) - (desc.dynamicVertexStride ? 0u : 1u);
    dynamic.pDynamicStates = dynamicStates;
    VkPipelineRenderingCreateInfo rendering{VK_STRUCTURE_TYPE_PIPELINE_RENDERING_CREATE_INFO};
    rendering.colorAttachmentCount = 1;
    rendering.pColorAttachmentFormats = &desc.colorFormat;
    rendering.depthAttachmentFormat = desc.depthFormat;
    rendering.stencilAttachmentFormat = desc.stencilFormat;

    VkGraphicsPipelineCreateInfo info{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO};
    info.pNext = &rendering;
    info.stageCount = 2;
    info.pStages = stages;
    info.pVertexInputState = &vertexInput;
    info.pInputAssemblyState = &assembly;
    info.pViewportState = &viewport;
    info.pRasterizationState = &raster;
    info.pMultisampleState = &multisample;
    info.pDepthStencilState = depthStencilState ? &depth : nullptr;
    info.pColorBlendState = &colorBlend;
    info.pDynamicState = &dynamic;
    info.layout = desc.layout;
    return checked(context,
                   context->vk.vkCreateGraphicsPipelines(context->device(), context->desc.pipelineCache, 1, &info,
                                                         context->allocator(), out),
                   out, desc.name);
}

}  // namespace canopy
