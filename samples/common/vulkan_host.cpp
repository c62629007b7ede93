#include "vulkan_host.h"

#include <algorithm>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace canopy::host {

namespace {

bool hasLayer(const char* name) {
    uint32_t count = 0;
    vkEnumerateInstanceLayerProperties(&count, nullptr);
    std::vector<VkLayerProperties> layers(count);
    vkEnumerateInstanceLayerProperties(&count, layers.data());
    for (const auto& l : layers)
        if (std::strcmp(l.layerName, name) == 0) return true;
    return false;
}

bool hasInstanceExtension(const char* name) {
    uint32_t count = 0;
    vkEnumerateInstanceExtensionProperties(nullptr, &count, nullptr);
    std::vector<VkExtensionProperties> exts(count);
    vkEnumerateInstanceExtensionProperties(nullptr, &count, exts.data());
    for (const auto& e : exts)
        if (std::strcmp(e.extensionName, name) == 0) return true;
    return false;
}

const char* deviceTypeName(VkPhysicalDeviceType t) {
    switch (t) {
        case VK_PHYSICAL_DEVICE_TYPE_CPU: return "cpu";
        case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return "discrete-gpu";
        case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return "integrated-gpu";
        case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return "virtual-gpu";
        default: return "other";
    }
}

}  // namespace

VkPhysicalDevice choosePhysicalDevice(VkInstance instance, bool preferCpu, const char* wanted, std::string* error) {
    uint32_t count = 0;
    vkEnumeratePhysicalDevices(instance, &count, nullptr);
    std::vector<VkPhysicalDevice> devices(count);
    vkEnumeratePhysicalDevices(instance, &count, devices.data());
    if (devices.empty()) {
        *error = "no Vulkan physical device";
        return VK_NULL_HANDLE;
    }
    const bool named = wanted && *wanted;
    std::vector<VkPhysicalDeviceProperties> props(devices.size());
    for (size_t i = 0; i < devices.size(); ++i) vkGetPhysicalDeviceProperties(devices[i], &props[i]);
    auto usable = [&](size_t i) { return props[i].apiVersion >= VK_API_VERSION_1_3; };
    for (size_t i = 0; i < devices.size(); ++i) {
        if (!usable(i)) continue;
        if (named ? std::to_string(i) == wanted || std::strstr(props[i].deviceName, wanted)
                  : !preferCpu || props[i].deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU)
            return devices[i];
    }
    for (size_t i = 0; i < devices.size() && !named; ++i)
        if (usable(i)) return devices[i];
    // Name what is there, so a misspelt CANOPY_VK_DEVICE can be corrected from the message alone.
    std::string present;
    for (size_t i = 0; i < devices.size(); ++i)
        present += (present.empty() ? "" : ", ") + std::to_string(i) + ": " + props[i].deviceName + " [" +
                   deviceTypeName(props[i].deviceType) + (usable(i) ? "" : ", below Vulkan 1.3") + "]";
    *error = (named ? std::string("no Vulkan 1.3 device matches CANOPY_VK_DEVICE=") + wanted : std::string("no Vulkan 1.3 device")) +
             " (devices present: " + present + ")";
    return VK_NULL_HANDLE;
}

void layoutBarrier(VkCommandBuffer cmd, VkImage image, const VkImageSubresourceRange& range, VkImageLayout from,
                   VkImageLayout to, VkPipelineStageFlags2 srcStage, VkAccessFlags2 srcAccess,
                   VkPipelineStageFlags2 dstStage, VkAccessFlags2 dstAccess) {
    const VkImageMemoryBarrier2 barrier{.sType = VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER_2, .srcStageMask = srcStage,
                                        .srcAccessMask = srcAccess, .dstStageMask = dstStage, .dstAccessMask = dstAccess,
                                        .oldLayout = from, .newLayout = to, .srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED,
                                        .dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED, .image = image,
                                        .subresourceRange = range};
    const VkDependencyInfo dependency{.sType = VK_STRUCTURE_TYPE_DEPENDENCY_INFO, .imageMemoryBarrierCount = 1,
                                      .pImageMemoryBarriers = &barrier};
    vkCmdPipelineBarrier2(cmd, &dependency);
}

void imageBarrier(VkCommandBuffer cmd, VkImage image, VkImageAspectFlags aspect, VkImageLayout oldLayout,
                  VkImageLayout newLayout, VkPipelineStageFlags2 srcStage, VkAccessFlags2 srcAccess,
                  VkPipelineStageFlags2 dstStage, VkAccessFlags2 dstAccess, uint32_t layerCount) {
    layoutBarrier(cmd, image, {aspect, 0, 1, 0, layerCount}, oldLayout, newLayout, srcStage, srcAccess, dstStage, dstAccess);
}

void memoryBarrier(VkCommandBuffer cmd, VkPipelineStageFlags2 srcStage, VkAccessFlags2 srcAccess,
                   VkPipelineStageFlags2 dstStage, VkAccessFlags2 dstAccess) {
    const VkMemoryBarrier2 barrier{.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER_2, .srcStageMask = srcStage,
                                   .srcAccessMask = srcAccess, .dstStageMask = dstStage, .dstAccessMask = dstAccess};
    const VkDependencyInfo dependency{.sType = VK_STRUCTURE_TYPE_DEPENDENCY_INFO, .memoryBarrierCount = 1,
                                      .pMemoryBarriers = &barrier};
    vkCmdPipelineBarrier2(cmd, &dependency);
}

VKAPI_ATTR VkBool32 VKAPI_CALL VulkanHost::debugCallback(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                         VkDebugUtilsMessageTypeFlagsEXT,
                                                         const VkDebugUtilsMessengerCallbackDataEXT* data, void* user) {
    auto* options = static_cast<HostOptions*>(user);
    if (options && options->onValidationMessage)
        options->onValidationMessage(severity, data->pMessageIdName ? data->pMessageIdName : "",
                                     data->pMessage ? data->pMessage : "");
    return VK_FALSE;
}

std::unique_ptr<VulkanHost> VulkanHost::create(const HostOptions& options, std::string* error) {
    auto fail = [&](const std::string& why) -> std::unique_ptr<VulkanHost> {
        if (error) *error = why;
        return nullptr;
    };
    static bool volkReady = volkInitialize() == VK_SUCCESS;
    if (!volkReady) return fail("no Vulkan loader (libvulkan.so.1) found");

    std::unique_ptr<VulkanHost> host(new VulkanHost());
    host->options_ = std::make_unique<HostOptions>(options);

    std::vector<const char*> layers;
    std::vector<const char*> extensions;
    const bool validation = options.validation && hasLayer("VK_LAYER_KHRONOS_validation");
    if (options.validation && !validation) return fail("VK_LAYER_KHRONOS_validation is not installed");
    if (validation) {
        layers.push_back("VK_LAYER_KHRONOS_validation");
        if (!hasInstanceExtension(VK_EXT_DEBUG_UTILS_EXTENSION_NAME)) return fail("VK_EXT_debug_utils is missing");
        extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    }

    VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
    app.pApplicationName = "canopy-host";
    app.pEngineName = "canopy";
    app.apiVersion = VK_API_VERSION_1_3;

    VkDebugUtilsMessengerCreateInfoEXT messengerInfo{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
    messengerInfo.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    messengerInfo.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                                VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
    messengerInfo.pfnUserCallback = &VulkanHost::debugCallback;
    messengerInfo.pUserData = host->options_.get();

    const VkValidationFeatureEnableEXT syncEnable = VK_VALIDATION_FEATURE_ENABLE_SYNCHRONIZATION_VALIDATION_EXT;
    VkValidationFeaturesEXT validationFeatures{VK_STRUCTURE_TYPE_VALIDATION_FEATURES_EXT};
    validationFeatures.enabledValidationFeatureCount = 1;
    validationFeatures.pEnabledValidationFeatures = &syncEnable;

    VkInstanceCreateInfo ici{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    ici.pApplicationInfo = &app;
    ici.enabledLayerCount = uint32_t(layers.size());
    ici.ppEnabledLayerNames = layers.data();
    ici.enabledExtensionCount = uint32_t(extensions.size());
    ici.ppEnabledExtensionNames = extensions.data();
    if (validation) {
        ici.pNext = &messengerInfo;
        if (options.synchronizationValidation) messengerInfo.pNext = &validationFeatures;
    }
    VkResult vr = vkCreateInstance(&ici, nullptr, &host->instance_);
    if (vr != VK_SUCCESS) return fail("vkCreateInstance failed (VkResult " + std::to_string(vr) + ")");
    // Loader trampolines (not volkLoadDevice): valid for every device, so several hosts can coexist.
    volkLoadInstance(host->instance_);
    if (validation) {
        messengerInfo.pNext = nullptr;
        vkCreateDebugUtilsMessengerEXT(host->instance_, &messengerInfo, nullptr, &host->messenger_);
        // volk's globals follow the newest instance: keep this instance's own destroy function.
        host->destroyMessenger_ = vkDestroyDebugUtilsMessengerEXT;
    }

    std::string chooseError;
    const VkPhysicalDevice chosen =
        choosePhysicalDevice(host->instance_, options.preferCpuDevice, std::getenv("CANOPY_VK_DEVICE"), &chooseError);
    if (!chosen) return fail(chooseError);
    uint32_t count = 0;
    host->physicalDevice_ = chosen;
    vkGetPhysicalDeviceProperties(chosen, &host->properties_);
    vkGetPhysicalDeviceMemoryProperties(chosen, &host->memory_);

    VkPhysicalDeviceDriverProperties driver{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES};
    VkPhysicalDeviceProperties2 props2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2, &driver};
    vkGetPhysicalDeviceProperties2(chosen, &props2);
    const uint32_t api = host->properties_.apiVersion;
    host->description_ = std::string(host->properties_.deviceName) + " (" + deviceTypeName(host->properties_.deviceType) +
                         "; " + driver.driverName + " " + driver.driverInfo + "; Vulkan " +
                         std::to_string(VK_API_VERSION_MAJOR(api)) + "." + std::to_string(VK_API_VERSION_MINOR(api)) + "." +
                         std::to_string(VK_API_VERSION_PATCH(api)) + ")";

    vkGetPhysicalDeviceQueueFamilyProperties(chosen, &count, nullptr);
    std::vector<VkQueueFamilyProperties> families(count);
    vkGetPhysicalDeviceQueueFamilyProperties(chosen, &count, families.data());
    bool found = false;
    for (uint32_t i = 0; i < count; ++i) {
        if ((families[i].queueFlags & (VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT)) ==
            (VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT)) {
            host->queueFamily_ = i;
            found = true;
            break;
        }
    }
    if (!found) return fail("no graphics+compute queue family");

    // Enable what is supported of what Canopy and the samples use.
    VkPhysicalDeviceVulkan13Features s13{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES};
    VkPhysicalDeviceVulkan12Features s12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES, &s13};
    VkPhysicalDeviceFeatures2 s2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2, &s12};
    vkGetPhysicalDeviceFeatures2(chosen, &s2);
    host->features13_.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES;
    host->features12_.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES;
    host->features2_.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2;
    host->features13_.dynamicRendering = s13.dynamicRendering && !options.disableDynamicRendering;
    host->features13_.synchronization2 = s13.synchronization2 && !options.disableSynchronization2;
    host->features13_.maintenance4 = s13.maintenance4;  // LocalSizeId (spec-constant workgroup sizes)
    host->features12_.hostQueryReset = s12.hostQueryReset;
    host->features12_.pNext = &host->features13_;
    host->features2_.pNext = &host->features12_;
    host->features2_.features.fragmentStoresAndAtomics = s2.features.fragmentStoresAndAtomics;
    host->features2_.features.shaderInt64 = s2.features.shaderInt64;
    host->features2_.features.depthClamp = s2.features.depthClamp;

    const float priority = 1.f;
    VkDeviceQueueCreateInfo qci{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
    qci.queueFamilyIndex = host->queueFamily_;
    qci.queueCount = 1;
    qci.pQueuePriorities = &priority;
    VkDeviceCreateInfo dci{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO, &host->features2_};
    dci.queueCreateInfoCount = 1;
    dci.pQueueCreateInfos = &qci;
    vr = vkCreateDevice(chosen, &dci, nullptr, &host->device_);
    if (vr != VK_SUCCESS) return fail("vkCreateDevice failed (VkResult " + std::to_string(vr) + ")");
    vkGetDeviceQueue(host->device_, host->queueFamily_, 0, &host->queue_);

    VkCommandPoolCreateInfo pci{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    pci.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT | VK_COMMAND_POOL_CREATE_TRANSIENT_BIT;
    pci.queueFamilyIndex = host->queueFamily_;
    if (vkCreateCommandPool(host->device_, &pci, nullptr, &host->pool_) != VK_SUCCESS) return fail("vkCreateCommandPool failed");
    VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    if (vkCreateFence(host->device_, &fci, nullptr, &host->fence_) != VK_SUCCESS) return fail("vkCreateFence failed");
    return host;
}

VulkanHost::~VulkanHost() {
    if (device_) {
        vkDeviceWaitIdle(device_);
        if (fence_) vkDestroyFence(device_, fence_, nullptr);
        if (pool_) vkDestroyCommandPool(device_, pool_, nullptr);
        vkDestroyDevice(device_, nullptr);
    }
    if (messenger_ && destroyMessenger_) destroyMessenger_(instance_, messenger_, nullptr);
    if (instance_) vkDestroyInstance(instance_, nullptr);
}

ContextDesc VulkanHost::contextDesc(MessageCallback callback, void* user) const {
    return {.instance = instance_, .physicalDevice = physicalDevice_, .device = device_, .queueFamilyIndex = queueFamily_,
            .getInstanceProcAddr = vkGetInstanceProcAddr, .getDeviceProcAddr = vkGetDeviceProcAddr,
            .enabledFeatures = &features2_, .messageCallback = callback, .messageUserData = user};
}

VkResult VulkanHost::submitAndWait(const std::function<void(VkCommandBuffer)>& record) {
    VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    ai.commandPool = pool_;
    ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    ai.commandBufferCount = 1;
    VkCommandBuffer cmd = VK_NULL_HANDLE;
    VkResult vr = vkAllocateCommandBuffers(device_, &ai, &cmd);
    if (vr != VK_SUCCESS) return vr;
    VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    vkBeginCommandBuffer(cmd, &bi);
    record(cmd);
    vr = vkEndCommandBuffer(cmd);
    if (vr == VK_SUCCESS) {
        VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
        si.commandBufferCount = 1;
        si.pCommandBuffers = &cmd;
        vr = vkQueueSubmit(queue_, 1, &si, fence_);
        if (vr == VK_SUCCESS) vr = vkWaitForFences(device_, 1, &fence_, VK_TRUE, UINT64_MAX);
        vkResetFences(device_, 1, &fence_);
    }
    vkFreeCommandBuffers(device_, pool_, 1, &cmd);
    return vr;
}

uint32_t VulkanHost::memoryType(uint32_t typeBits, VkMemoryPropertyFlags flags) const {
    for (uint32_t i = 0; i < memory_.memoryTypeCount; ++i)
        if ((typeBits & (1u << i)) && (memory_.memoryTypes[i].propertyFlags & flags) == flags) return i;
    throw std::runtime_error("no memory type with the requested flags");
}

HostBuffer VulkanHost::createBuffer(VkDeviceSize size, VkBufferUsageFlags usage, bool hostVisible) {
    HostBuffer b;
    const VkBufferCreateInfo info{.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO, .size = size, .usage = usage};
    if (vkCreateBuffer(device_, &info, nullptr, &b.buffer) != VK_SUCCESS) throw std::runtime_error("vkCreateBuffer failed");
    VkMemoryRequirements req{};
    vkGetBufferMemoryRequirements(device_, b.buffer, &req);
    const VkMemoryPropertyFlags flags = hostVisible
                                            ? VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT
                                            : VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
    const VkMemoryAllocateInfo allocation{.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO, .allocationSize = req.size,
                                          .memoryTypeIndex = memoryType(req.memoryTypeBits, flags)};
    if (vkAllocateMemory(device_, &allocation, nullptr, &b.memory) != VK_SUCCESS) throw std::runtime_error("vkAllocateMemory failed");
    vkBindBufferMemory(device_, b.buffer, b.memory, 0);
    if (hostVisible) vkMapMemory(device_, b.memory, 0, VK_WHOLE_SIZE, 0, &b.mapped);
    b.size = size;
    return b;
}

void VulkanHost::destroy(HostBuffer& b) {
    if (b.buffer) vkDestroyBuffer(device_, b.buffer, nullptr);
    if (b.memory) vkFreeMemory(device_, b.memory, nullptr);
    b = {};
}

HostImage VulkanHost::createImage(VkFormat format, VkExtent2D extent, VkImageUsageFlags usage, VkImageAspectFlags aspect,
                                 uint32_t layers, bool arrayView) {
    HostImage img;
    layers = std::max(layers, 1u);
    const VkImageCreateInfo info{.sType = VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO, .imageType = VK_IMAGE_TYPE_2D,
                                 .format = format, .extent = {extent.width, extent.height, 1}, .mipLevels = 1,
                                 .arrayLayers = layers, .samples = VK_SAMPLE_COUNT_1_BIT, .tiling = VK_IMAGE_TILING_OPTIMAL,
                                 .usage = usage};
    if (vkCreateImage(device_, &info, nullptr, &img.image) != VK_SUCCESS) throw std::runtime_error("vkCreateImage failed");
    VkMemoryRequirements req{};
    vkGetImageMemoryRequirements(device_, img.image, &req);
    const VkMemoryAllocateInfo allocation{.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO, .allocationSize = req.size,
                                          .memoryTypeIndex = memoryType(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT)};
    if (vkAllocateMemory(device_, &allocation, nullptr, &img.memory) != VK_SUCCESS) throw std::runtime_error("vkAllocateMemory failed");
    vkBindImageMemory(device_, img.image, img.memory, 0);
    const VkImageViewCreateInfo view{.sType = VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO, .image = img.image,
                                     .viewType = layers > 1 || arrayView ? VK_IMAGE_VIEW_TYPE_2D_ARRAY : VK_IMAGE_VIEW_TYPE_2D,
                                     .format = format, .subresourceRange = {aspect, 0, 1, 0, layers}};
    if (vkCreateImageView(device_, &view, nullptr, &img.view) != VK_SUCCESS) throw std::runtime_error("vkCreateImageView failed");
    img.format = format;
    img.extent = extent;
    return img;
}

void VulkanHost::destroy(HostImage& img) {
    if (img.view) vkDestroyImageView(device_, img.view, nullptr);
    if (img.image) vkDestroyImage(device_, img.image, nullptr);
    if (img.memory) vkFreeMemory(device_, img.memory, nullptr);
    img = {};
}

static uint32_t bytesPerTexel(VkFormat format) {
    switch (format) {
        case VK_FORMAT_R8_UNORM: return 1;
        case VK_FORMAT_R8G8B8A8_UNORM:
        case VK_FORMAT_R8G8B8A8_SRGB:
        case VK_FORMAT_B8G8R8A8_UNORM:
        case VK_FORMAT_R32_UINT:
        case VK_FORMAT_R32_SFLOAT:
        case VK_FORMAT_R16G16_UNORM:
        case VK_FORMAT_D32_SFLOAT: return 4;
        case VK_FORMAT_S8_UINT: return 1;
        case VK_FORMAT_R16G16B16A16_SFLOAT:
        case VK_FORMAT_R16G16B16A16_UNORM:
        case VK_FORMAT_R32G32_SFLOAT: return 8;
        case VK_FORMAT_R32G32B32A32_SFLOAT: return 16;
        default: throw std::runtime_error("readImage: unsupported format");
    }
}

std::vector<uint8_t> VulkanHost::readImage(VkImage image, VkFormat format, VkExtent2D extent, VkImageLayout layout,
                                           uint32_t layer) {
    const VkDeviceSize size = VkDeviceSize(extent.width) * extent.height * bytesPerTexel(format);
    HostBuffer staging = createBuffer(size, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true);
    const VkImageAspectFlags aspect = format == VK_FORMAT_D32_SFLOAT ? VK_IMAGE_ASPECT_DEPTH_BIT
                                      : format == VK_FORMAT_S8_UINT  ? VK_IMAGE_ASPECT_STENCIL_BIT
                                                                     : VK_IMAGE_ASPECT_COLOR_BIT;
    submitAndWait([&](VkCommandBuffer cmd) {
        const VkImageSubresourceRange range{aspect, 0, 1, layer, 1};
        layoutBarrier(cmd, image, range, layout, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT,
                      VK_ACCESS_2_MEMORY_WRITE_BIT, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_READ_BIT);
        VkBufferImageCopy region{};
        region.imageSubresource = {aspect, 0, layer, 1};
        region.imageExtent = {extent.width, extent.height, 1};
        vkCmdCopyImageToBuffer(cmd, image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, staging.buffer, 1, &region);
        // Back to `layout` (an UNDEFINED image is left GENERAL: UNDEFINED is not a valid new layout).
        layoutBarrier(cmd, image, range, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL,
                      layout == VK_IMAGE_LAYOUT_UNDEFINED ? VK_IMAGE_LAYOUT_GENERAL : layout, VK_PIPELINE_STAGE_2_COPY_BIT,
                      VK_ACCESS_2_TRANSFER_READ_BIT, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT,
                      VK_ACCESS_2_MEMORY_READ_BIT | VK_ACCESS_2_MEMORY_WRITE_BIT);
        memoryBarrier(cmd, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_HOST_BIT,
                      VK_ACCESS_2_HOST_READ_BIT);
    });
    std::vector<uint8_t> out(size);
    std::memcpy(out.data(), staging.mapped, size);
    destroy(staging);
    return out;
}

}  // namespace canopy::host
