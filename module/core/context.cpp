// Context creation: loads the device table through the host's proc-addr functions and checks every
// capability Canopy relies on, naming the first thing that is missing.
#include "context_internal.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>

namespace canopy {

const char* resultString(Result result) noexcept {
    switch (result) {
        case Result::Success: return "Success";
        case Result::InvalidArgument: return "InvalidArgument";
        case Result::Unsupported: return "Unsupported";
        case Result::MissingFunction: return "MissingFunction";
        case Result::OutOfHostMemory: return "OutOfHostMemory";
        case Result::OutOfDeviceMemory: return "OutOfDeviceMemory";
        case Result::NotReady: return "NotReady";
        case Result::VulkanError: return "VulkanError";
    }
    return "UnknownResult";
}

Version runtimeVersion() noexcept { return {CANOPY_VERSION_MAJOR, CANOPY_VERSION_MINOR, CANOPY_VERSION_PATCH}; }

static void vreport(const ContextDesc& desc, MessageSeverity severity, const char* format, va_list args) {
    if (!desc.messageCallback) return;
    char text[1024];
    std::vsnprintf(text, sizeof text, format, args);
    desc.messageCallback(severity, text, desc.messageUserData);
}

static void report(const ContextDesc& desc, MessageSeverity severity, const char* format, ...)
    __attribute__((format(printf, 3, 4)));
static void report(const ContextDesc& desc, MessageSeverity severity, const char* format, ...) {
    va_list args;
    va_start(args, format);
    vreport(desc, severity, format, args);
    va_end(args);
}

void Context::message(MessageSeverity severity, const char* format, ...) const {
    va_list args;
    va_start(args, format);
    vreport(desc, severity, format, args);
    va_end(args);
}

// Every host allocation uses one alignment so the matching aligned delete needs no bookkeeping.
constexpr size_t kHostAlignment = 64;

static void* allocateWith(const VkAllocationCallbacks* callbacks, size_t bytes) noexcept {
    if (callbacks && callbacks->pfnAllocation)
        return callbacks->pfnAllocation(callbacks->pUserData, bytes, kHostAlignment, VK_SYSTEM_ALLOCATION_SCOPE_OBJECT);
    return ::operator new(bytes, std::align_val_t(kHostAlignment), std::nothrow);
}

static void freeWith(const VkAllocationCallbacks* callbacks, void* memory) noexcept {
    if (!memory) return;
    if (callbacks && callbacks->pfnFree)
        callbacks->pfnFree(callbacks->pUserData, memory);
    else
        ::operator delete(memory, std::align_val_t(kHostAlignment));
}

void* hostAllocate(const Context* context, size_t bytes, size_t alignment) noexcept {
    if (alignment > kHostAlignment) return nullptr;
    return allocateWith(context ? context->allocator() : nullptr, bytes);
}

void hostFree(const Context* context, void* memory) noexcept { freeWith(context ? context->allocator() : nullptr, memory); }

Result vulkanFailure(const Context* context, VkResult result, const char* what) noexcept {
    Result mapped = Result::VulkanError;
    if (result == VK_ERROR_OUT_OF_HOST_MEMORY) mapped = Result::OutOfHostMemory;
    if (result == VK_ERROR_OUT_OF_DEVICE_MEMORY) mapped = Result::OutOfDeviceMemory;
    if (context) context->message(MessageSeverity::Error, "%s failed with VkResult %d", what, int(result));
    return mapped;
}

namespace {

// Every device function Canopy calls. Creation refuses, naming the function, if one is null.
constexpr const char* kRequiredDeviceFunctions[] = {
    "vkAllocateDescriptorSets", "vkAllocateMemory", "vkBindBufferMemory", "vkBindImageMemory",
    "vkCmdBeginRendering", "vkCmdBindDescriptorSets", "vkCmdBindIndexBuffer", "vkCmdBindPipeline",
    "vkCmdBindVertexBuffers", "vkCmdBindVertexBuffers2", "vkCmdClearColorImage", "vkCmdCopyBuffer", "vkCmdCopyBufferToImage",
    "vkCmdCopyImageToBuffer", "vkCmdDispatch", "vkCmdDrawIndexed", "vkCmdEndRendering", "vkCmdFillBuffer",
    "vkCmdPipelineBarrier2", "vkCmdPushConstants", "vkCmdResetQueryPool", "vkCmdSetScissor",
    "vkCmdSetViewport", "vkCmdWriteTimestamp2", "vkCreateBuffer", "vkCreateComputePipelines",
    "vkCreateDescriptorPool", "vkCreateDescriptorSetLayout", "vkCreateGraphicsPipelines", "vkCreateImage",
    "vkCreateImageView", "vkCreatePipelineLayout", "vkCreateQueryPool", "vkCreateSampler",
    "vkCreateShaderModule", "vkDestroyBuffer", "vkDestroyDescriptorPool", "vkDestroyDescriptorSetLayout",
    "vkDestroyImage", "vkDestroyImageView", "vkDestroyPipeline", "vkDestroyPipelineLayout",
    "vkDestroyQueryPool", "vkDestroySampler", "vkDestroyShaderModule", "vkFreeMemory",
    "vkGetBufferMemoryRequirements", "vkGetImageMemoryRequirements", "vkGetQueryPoolResults", "vkMapMemory",
    "vkUpdateDescriptorSets",
};

void loadDeviceTable(VolkDeviceTable* table, VkDevice device, PFN_vkGetDeviceProcAddr getDeviceProcAddr) {
#include "volk_device_table.inc"
}

struct FormatNeed {
    VkFormat format;
    VkFormatFeatureFlags features;
    const char* name;
    const char* what;
};

}  // namespace

Result createContext(const ContextDesc& desc, Context** outContext) noexcept {
    if (!outContext) return Result::InvalidArgument;
    *outContext = nullptr;
    if (!desc.instance || !desc.physicalDevice || !desc.device) {
        report(desc, MessageSeverity::Error, "ContextDesc needs instance, physicalDevice and device (one is VK_NULL_HANDLE)");
        return Result::InvalidArgument;
    }
    if (!desc.getInstanceProcAddr) {
        report(desc, MessageSeverity::Error, "ContextDesc.getInstanceProcAddr is null (function vkGetInstanceProcAddr)");
        return Result::MissingFunction;
    }
    if (!desc.getDeviceProcAddr) {
        report(desc, MessageSeverity::Error, "ContextDesc.getDeviceProcAddr is null (function vkGetDeviceProcAddr)");
        return Result::MissingFunction;
    }

    InstanceFunctions inst{};
#define CANOPY_LOAD_INSTANCE(member, name)                                                                 \
    inst.member = reinterpret_cast<PFN_##name>(desc.getInstanceProcAddr(desc.instance, #name));            \
    if (!inst.member) {                                                                                    \
        report(desc, MessageSeverity::Error, "missing instance function %s", #name);                       \
        return Result::MissingFunction;                                                                    \
    }
    CANOPY_LOAD_INSTANCE(getPhysicalDeviceProperties2, vkGetPhysicalDeviceProperties2)
    CANOPY_LOAD_INSTANCE(getPhysicalDeviceFeatures2, vkGetPhysicalDeviceFeatures2)
    CANOPY_LOAD_INSTANCE(getPhysicalDeviceFormatProperties, vkGetPhysicalDeviceFormatProperties)
    CANOPY_LOAD_INSTANCE(getPhysicalDeviceMemoryProperties, vkGetPhysicalDeviceMemoryProperties)
    CANOPY_LOAD_INSTANCE(getPhysicalDeviceQueueFamilyProperties, vkGetPhysicalDeviceQueueFamilyProperties)
#undef CANOPY_LOAD_INSTANCE

    VkPhysicalDeviceProperties2 props2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
    inst.getPhysicalDeviceProperties2(desc.physicalDevice, &props2);
    const VkPhysicalDeviceProperties& props = props2.properties;
    if (props.apiVersion < VK_API_VERSION_1_3) {
        report(desc, MessageSeverity::Error, "device '%s' reports Vulkan %u.%u; Canopy needs Vulkan 1.3 (apiVersion)",
               props.deviceName, VK_API_VERSION_MAJOR(props.apiVersion), VK_API_VERSION_MINOR(props.apiVersion));
        return Result::Unsupported;
    }

    // Features: the enabled chain when the host gave one, else what the device supports.
    VkPhysicalDeviceVulkan13Features supported13{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES};
    VkPhysicalDeviceFeatures2 supported{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2, &supported13};
    inst.getPhysicalDeviceFeatures2(desc.physicalDevice, &supported);
    const VkPhysicalDeviceVulkan13Features* features13 = &supported13;
    const char* featureSource = "supported by the device";
    if (desc.enabledFeatures) {
        features13 = nullptr;
        featureSource = "enabled in ContextDesc.enabledFeatures";
        for (auto* next = static_cast<const VkBaseInStructure*>(desc.enabledFeatures->pNext); next; next = next->pNext) {
            if (next->sType == VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES)
                features13 = reinterpret_cast<const VkPhysicalDeviceVulkan13Features*>(next);
        }
        if (!features13) {
            report(desc, MessageSeverity::Error,
                   "ContextDesc.enabledFeatures has no VkPhysicalDeviceVulkan13Features in its pNext chain: "
                   "cannot tell whether dynamicRendering and synchronization2 are enabled");
            return Result::Unsupported;
        }
    }
    if (!features13->dynamicRendering) {
        report(desc, MessageSeverity::Error, "feature VkPhysicalDeviceVulkan13Features::dynamicRendering is not %s", featureSource);
        return Result::Unsupported;
    }
    if (!features13->maintenance4) {
        // Compute shaders size their workgroups with specialization constants (SPIR-V LocalSizeId).
        report(desc, MessageSeverity::Error, "feature VkPhysicalDeviceVulkan13Features::maintenance4 is not %s", featureSource);
        return Result::Unsupported;
    }
    if (!features13->synchronization2) {
        report(desc, MessageSeverity::Error, "feature VkPhysicalDeviceVulkan13Features::synchronization2 is not %s", featureSource);
        return Result::Unsupported;
    }

    const FormatNeed formats[] = {
        {VK_FORMAT_R32G32B32A32_SFLOAT,
         VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BIT | VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BLEND_BIT | VK_FORMAT_FEATURE_SAMPLED_IMAGE_BIT,
         "VK_FORMAT_R32G32B32A32_SFLOAT", "colour attachment with blending and sampled image (light map)"},
        {VK_FORMAT_R32_UINT, VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BIT | VK_FORMAT_FEATURE_STORAGE_IMAGE_BIT,
         "VK_FORMAT_R32_UINT", "colour attachment and storage image (bake ID cube)"},
        {VK_FORMAT_D32_SFLOAT, VK_FORMAT_FEATURE_DEPTH_STENCIL_ATTACHMENT_BIT, "VK_FORMAT_D32_SFLOAT",
         "depth attachment (bake depth test)"},
        {VK_FORMAT_R8_UNORM, VK_FORMAT_FEATURE_SAMPLED_IMAGE_BIT | VK_FORMAT_FEATURE_TRANSFER_DST_BIT,
         "VK_FORMAT_R8_UNORM", "sampled image (leaf alpha masks)"},
    };
    for (const FormatNeed& need : formats) {
        VkFormatProperties fp{};
        inst.getPhysicalDeviceFormatProperties(desc.physicalDevice, need.format, &fp);
        if ((fp.optimalTilingFeatures & need.features) != need.features) {
            report(desc, MessageSeverity::Error, "format %s lacks optimal-tiling support as %s", need.name, need.what);
            return Result::Unsupported;
        }
    }

    uint32_t familyCount = 0;
    inst.getPhysicalDeviceQueueFamilyProperties(desc.physicalDevice, &familyCount, nullptr);
    if (desc.queueFamilyIndex >= familyCount || familyCount > 64) {
        report(desc, MessageSeverity::Error, "queueFamilyIndex %u is out of range (device has %u families)",
               desc.queueFamilyIndex, familyCount);
        return Result::InvalidArgument;
    }
    VkQueueFamilyProperties families[64];
    inst.getPhysicalDeviceQueueFamilyProperties(desc.physicalDevice, &familyCount, families);
    const VkQueueFamilyProperties& family = families[desc.queueFamilyIndex];
    const VkQueueFlags needFlags = VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT;
    if ((family.queueFlags & needFlags) != needFlags) {
        report(desc, MessageSeverity::Error, "queue family %u lacks graphics+compute (Canopy records raster and compute passes)",
               desc.queueFamilyIndex);
        return Result::Unsupported;
    }
    if (family.timestampValidBits == 0)
        report(desc, MessageSeverity::Warning, "queue family %u has no timestamps: timings will read as 0", desc.queueFamilyIndex);
    if (props.limits.maxImageArrayLayers < 6u || props.limits.maxImageDimension2D < 4096) {
        report(desc, MessageSeverity::Error, "limit maxImageDimension2D %u < 4096 or maxImageArrayLayers %u < 6",
               props.limits.maxImageDimension2D, props.limits.maxImageArrayLayers);
        return Result::Unsupported;
    }

    VolkDeviceTable table{};
    loadDeviceTable(&table, desc.device, desc.getDeviceProcAddr);
    for (const char* name : kRequiredDeviceFunctions) {
        if (!desc.getDeviceProcAddr(desc.device, name)) {
            report(desc, MessageSeverity::Error, "missing device function %s (is the device Vulkan 1.3?)", name);
            return Result::MissingFunction;
        }
    }

    Context* context = static_cast<Context*>(allocateWith(desc.allocator, sizeof(Context)));
    if (!context) {
        report(desc, MessageSeverity::Error, "out of host memory creating the Canopy context");
        return Result::OutOfHostMemory;
    }
    new (context) Context();
    context->desc = desc;
    context->vk = table;
    context->instance = inst;
    context->properties = props;
    inst.getPhysicalDeviceMemoryProperties(desc.physicalDevice, &context->memoryProperties);
    context->timestampValidBits = family.timestampValidBits;
    context->timestampPeriodNs = props.limits.timestampPeriod;
    *outContext = context;
    return Result::Success;
}

void destroyContext(Context* context) noexcept {
    if (!context) return;
    const VkAllocationCallbacks* callbacks = context->desc.allocator;
    context->~Context();
    freeWith(callbacks, context);
}

}  // namespace canopy
