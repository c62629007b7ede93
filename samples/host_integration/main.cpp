// The host contract, shown end to end by a minimal engine-style host:
//   * the HOST creates the instance, device and queue (plain volk here), and owns the command
//     pool, command buffers, fences and every submission;
//   * it hands Canopy its handles and proc-addr functions (canopy::ContextDesc);
//   * each frame it records canopy::recordLightPass into ITS OWN command buffer, outside any
//     rendering scope, telling Canopy the state it wants the light map in (ImageState), then adds
//     its own commands and submits. Canopy never begins, ends or submits anything.
// Prints the light map statistics of the last frame; exits non-zero on any failure (and on any
// validation error when CANOPY_VALIDATION=1 and the layer is installed).
#include <canopy/canopy.h>
#include <canopy/scene.h>

#include <volk.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace {

int gValidationErrors = 0;

VKAPI_ATTR VkBool32 VKAPI_CALL onDebugMessage(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                              VkDebugUtilsMessageTypeFlagsEXT, const VkDebugUtilsMessengerCallbackDataEXT* data,
                                              void*) {
    const char* message = data && data->pMessage ? data->pMessage : "";
    if (std::strncmp(message, "loader_", 7) == 0) return VK_FALSE;
    const bool error = severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    gValidationErrors += error;
    std::fprintf(stderr, "validation %s: %s\n", error ? "ERROR" : "warning", message);
    return VK_FALSE;
}

void onCanopyMessage(canopy::MessageSeverity severity, const char* message, void*) {
    std::fprintf(stderr, "canopy %s: %s\n", severity == canopy::MessageSeverity::Error ? "error" : "info", message);
}

bool hasLayer(const char* name) {
    uint32_t count = 0;
    vkEnumerateInstanceLayerProperties(&count, nullptr);
    std::vector<VkLayerProperties> layers(count);
    vkEnumerateInstanceLayerProperties(&count, layers.data());
    for (const auto& l : layers)
        if (std::strcmp(l.layerName, name) == 0) return true;
    return false;
}

int die(const char* what) {
    std::fprintf(stderr, "host_integration: %s\n", what);
    return 1;
}

}  // namespace

int main() {
    // ---- the engine's own Vulkan setup ----
    if (volkInitialize() != VK_SUCCESS) return die("no Vulkan loader");
    const char* validationEnv = std::getenv("CANOPY_VALIDATION");
    const bool validation = (!validationEnv || std::strcmp(validationEnv, "0") != 0) && hasLayer("VK_LAYER_KHRONOS_validation");
    const char* layer = "VK_LAYER_KHRONOS_validation";
    const char* debugExtension = VK_EXT_DEBUG_UTILS_EXTENSION_NAME;
    VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
    app.pApplicationName = "canopy-host-integration";
    app.apiVersion = VK_API_VERSION_1_3;
    VkInstanceCreateInfo ici{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    ici.pApplicationInfo = &app;
    ici.enabledLayerCount = validation ? 1 : 0;
    ici.ppEnabledLayerNames = &layer;
    ici.enabledExtensionCount = validation ? 1 : 0;
    ici.ppEnabledExtensionNames = &debugExtension;
    VkInstance instance = VK_NULL_HANDLE;
    if (vkCreateInstance(&ici, nullptr, &instance) != VK_SUCCESS) return die("vkCreateInstance failed");
    volkLoadInstanceOnly(instance);
    VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
    if (validation) {
        VkDebugUtilsMessengerCreateInfoEXT mci{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
        mci.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
        mci.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT;
        mci.pfnUserCallback = onDebugMessage;
        vkCreateDebugUtilsMessengerEXT(instance, &mci, nullptr, &messenger);
    }

    uint32_t count = 0;
    vkEnumeratePhysicalDevices(instance, &count, nullptr);
    std::vector<VkPhysicalDevice> gpus(count);
    vkEnumeratePhysicalDevices(instance, &count, gpus.data());
    VkPhysicalDevice gpu = VK_NULL_HANDLE;
    VkPhysicalDeviceProperties props{};
    for (VkPhysicalDevice candidate : gpus) {
        vkGetPhysicalDeviceProperties(candidate, &props);
        if (props.apiVersion >= VK_API_VERSION_1_3) {
            gpu = candidate;
            break;
        }
    }
    if (!gpu) return die("no Vulkan 1.3 device");
    vkGetPhysicalDeviceQueueFamilyProperties(gpu, &count, nullptr);
    std::vector<VkQueueFamilyProperties> families(count);
    vkGetPhysicalDeviceQueueFamilyProperties(gpu, &count, families.data());
    uint32_t family = UINT32_MAX;
    for (uint32_t i = 0; i < count && family == UINT32_MAX; ++i)
        if ((families[i].queueFlags & VK_QUEUE_GRAPHICS_BIT) && (families[i].queueFlags & VK_QUEUE_COMPUTE_BIT)) family = i;
    if (family == UINT32_MAX) return die("no graphics+compute queue family");

    // The features Canopy checks (canopy::createContext names any that is missing):
    // dynamicRendering, synchronization2, maintenance4 (1.3), hostQueryReset (1.2) when supported.
    VkPhysicalDeviceVulkan13Features s13{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES};
    VkPhysicalDeviceVulkan12Features s12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES, &s13};
    VkPhysicalDeviceFeatures2 supported{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2, &s12};
    vkGetPhysicalDeviceFeatures2(gpu, &supported);
    VkPhysicalDeviceVulkan13Features f13{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES};
    f13.dynamicRendering = s13.dynamicRendering;
    f13.synchronization2 = s13.synchronization2;
    f13.maintenance4 = s13.maintenance4;
    VkPhysicalDeviceVulkan12Features f12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES, &f13};
    f12.hostQueryReset = s12.hostQueryReset;
    VkPhysicalDeviceFeatures2 features{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2, &f12};
    features.features.fragmentStoresAndAtomics = supported.features.fragmentStoresAndAtomics;
    const float priority = 1.f;
    VkDeviceQueueCreateInfo qci{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
    qci.queueFamilyIndex = family;
    qci.queueCount = 1;
    qci.pQueuePriorities = &priority;
    VkDeviceCreateInfo dci{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO, &features};
    dci.queueCreateInfoCount = 1;
    dci.pQueueCreateInfos = &qci;
    VkDevice device = VK_NULL_HANDLE;
    if (vkCreateDevice(gpu, &dci, nullptr, &device) != VK_SUCCESS) return die("vkCreateDevice failed");
    volkLoadDevice(device);
    VkQueue queue = VK_NULL_HANDLE;
    vkGetDeviceQueue(device, family, 0, &queue);
    std::printf("host_integration: device %s\n", props.deviceName);

    // ---- hand the device to Canopy ----
    canopy::ContextDesc desc;
    desc.instance = instance;
    desc.physicalDevice = gpu;
    desc.device = device;
    desc.queueFamilyIndex = family;
    desc.getInstanceProcAddr = vkGetInstanceProcAddr;
    desc.getDeviceProcAddr = vkGetDeviceProcAddr;
    desc.enabledFeatures = &features;
    desc.messageCallback = onCanopyMessage;
    canopy::Context* context = nullptr;
    if (canopy::createContext(desc, &context) != canopy::Result::Success) return die("canopy::createContext refused the device");

    // ---- a light pass for a small procedural tree ----
    canopy::scene::ProceduralTreeParams params;
    params.leafCount = 800;
    params.ground = false;
    const canopy::scene::Scene tree = canopy::scene::makeProceduralTree(params);
    const canopy::scene::CanopyGeometry geometry = canopy::scene::buildCanopyGeometry(tree, false);
    canopy::LightPassDesc lpd;
    lpd.geometry = geometry.geometry();
    lpd.masks = geometry.masks();
    lpd.width = lpd.height = 128;
    canopy::MemoryReport memory;
    if (canopy::queryLightPassMemory(context, lpd, &memory) == canopy::Result::Success)
        std::printf("host_integration: light pass will allocate %llu bytes in %u resources\n",
                    (unsigned long long)memory.totalBytes, memory.count);
    canopy::LightPass* pass = nullptr;
    if (canopy::createLightPass(context, lpd, &pass) != canopy::Result::Success) return die("canopy::createLightPass failed");
    const canopy::LightMapInfo info = canopy::lightMapInfo(pass);

    // Readback buffer the host uses to inspect the last frame's map.
    const VkDeviceSize mapBytes = VkDeviceSize(info.extent.width) * info.extent.height * 16;
    VkBufferCreateInfo bci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    bci.size = mapBytes;
    bci.usage = VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    VkBuffer readback = VK_NULL_HANDLE;
    vkCreateBuffer(device, &bci, nullptr, &readback);
    VkMemoryRequirements req{};
    vkGetBufferMemoryRequirements(device, readback, &req);
    VkPhysicalDeviceMemoryProperties memProps{};
    vkGetPhysicalDeviceMemoryProperties(gpu, &memProps);
    uint32_t memoryType = UINT32_MAX;
    const VkMemoryPropertyFlags wanted = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
    for (uint32_t i = 0; i < memProps.memoryTypeCount && memoryType == UINT32_MAX; ++i)
        if ((req.memoryTypeBits & (1u << i)) && (memProps.memoryTypes[i].propertyFlags & wanted) == wanted) memoryType = i;
    if (memoryType == UINT32_MAX) return die("no host-visible memory");
    VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    mai.allocationSize = req.size;
    mai.memoryTypeIndex = memoryType;
    VkDeviceMemory readbackMemory = VK_NULL_HANDLE;
    if (vkAllocateMemory(device, &mai, nullptr, &readbackMemory) != VK_SUCCESS) return die("vkAllocateMemory failed");
    vkBindBufferMemory(device, readback, readbackMemory, 0);

    // ---- the frame loop: the host's pool, command buffer, fence and submit ----
    VkCommandPoolCreateInfo pci{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    pci.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    pci.queueFamilyIndex = family;
    VkCommandPool pool = VK_NULL_HANDLE;
    vkCreateCommandPool(device, &pci, nullptr, &pool);
    VkCommandBufferAllocateInfo cai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    cai.commandPool = pool;
    cai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    cai.commandBufferCount = 1;
    VkCommandBuffer cmd = VK_NULL_HANDLE;
    vkAllocateCommandBuffers(device, &cai, &cmd);
    VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    fci.flags = VK_FENCE_CREATE_SIGNALED_BIT;
    VkFence fence = VK_NULL_HANDLE;
    vkCreateFence(device, &fci, nullptr, &fence);

    const int frames = 4;
    int status = 0;
    for (int frame = 0; frame < frames && status == 0; ++frame) {
        vkWaitForFences(device, 1, &fence, VK_TRUE, UINT64_MAX);  // the previous frame is done with the map
        vkResetFences(device, 1, &fence);
        // The sun moves a little every frame.
        const float angle = 0.3f + 0.1f * float(frame);
        canopy::DirectionalLight light;
        light.direction[0] = std::sin(angle);
        light.direction[1] = -1.f;
        light.direction[2] = 0.3f * std::cos(angle);
        if (canopy::setLight(pass, light) != canopy::Result::Success) status = die("canopy::setLight failed");

        vkResetCommandBuffer(cmd, 0);
        VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
        begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
        vkBeginCommandBuffer(cmd, &begin);
        const bool last = frame == frames - 1;
        // Where the host will use the map next: normally sampled by its materials; on the last frame
        // it copies it out for the statistics below.
        canopy::ImageState consumer;
        consumer.layout = last ? VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL : VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL;
        consumer.stage = last ? VK_PIPELINE_STAGE_2_COPY_BIT : VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT;
        consumer.access = last ? VK_ACCESS_2_TRANSFER_READ_BIT : VK_ACCESS_2_SHADER_SAMPLED_READ_BIT;
        if (canopy::recordLightPass(pass, cmd, consumer) != canopy::Result::Success) status = die("recordLightPass failed");
        if (last) {
            VkBufferImageCopy region{};
            region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
            region.imageExtent = {info.extent.width, info.extent.height, 1};
            vkCmdCopyImageToBuffer(cmd, info.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, readback, 1, &region);
            VkMemoryBarrier2 toHost{VK_STRUCTURE_TYPE_MEMORY_BARRIER_2};
            toHost.srcStageMask = VK_PIPELINE_STAGE_2_COPY_BIT;
            toHost.srcAccessMask = VK_ACCESS_2_TRANSFER_WRITE_BIT;
            toHost.dstStageMask = VK_PIPELINE_STAGE_2_HOST_BIT;
            toHost.dstAccessMask = VK_ACCESS_2_HOST_READ_BIT;
            VkDependencyInfo dep{VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
            dep.memoryBarrierCount = 1;
            dep.pMemoryBarriers = &toHost;
            vkCmdPipelineBarrier2(cmd, &dep);
        }
        vkEndCommandBuffer(cmd);
        VkCommandBufferSubmitInfo cbsi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_SUBMIT_INFO};
        cbsi.commandBuffer = cmd;
        VkSubmitInfo2 submit{VK_STRUCTURE_TYPE_SUBMIT_INFO_2};
        submit.commandBufferInfoCount = 1;
        submit.pCommandBufferInfos = &cbsi;
        if (vkQueueSubmit2(queue, 1, &submit, fence) != VK_SUCCESS) status = die("vkQueueSubmit2 failed");
    }
    vkWaitForFences(device, 1, &fence, VK_TRUE, UINT64_MAX);

    if (status == 0) {
        void* mapped = nullptr;
        vkMapMemory(device, readbackMemory, 0, VK_WHOLE_SIZE, 0, &mapped);
        const float* texels = static_cast<const float*>(mapped);
        size_t covered = 0;
        float zNearMin = 1.f, zFarMax = 0.f, countMax = 0.f;
        double countSum = 0.0;
        for (size_t i = 0; i < size_t(info.extent.width) * info.extent.height; ++i) {
            const float zn = texels[i * 4], zf = 1.f - texels[i * 4 + 1], c = texels[i * 4 + 3];
            if (!(c > 0.f)) continue;
            ++covered;
            zNearMin = std::fmin(zNearMin, zn);
            zFarMax = std::fmax(zFarMax, zf);
            countMax = std::fmax(countMax, c);
            countSum += c;
        }
        vkUnmapMemory(device, readbackMemory);
        double ns = 0.0;
        const bool timed = canopy::readLightPassTiming(pass, &ns) == canopy::Result::Success;
        std::printf("host_integration: %d frames; light map %ux%u: %zu texels covered (%.1f%%), Zn min %.4f, Zf max %.4f, "
                    "count max %.2f, mean %.2f; last light pass %s%.3f ms\n",
                    frames, info.extent.width, info.extent.height, covered,
                    100.0 * double(covered) / double(info.extent.width * info.extent.height), zNearMin, zFarMax, countMax,
                    covered ? countSum / double(covered) : 0.0, timed ? "" : "(no timing) ", ns * 1e-6);
        if (covered == 0) status = die("the light map is empty");
        if (!(zNearMin <= zFarMax)) status = die("the light map has Zn > Zf everywhere");
    }

    // ---- teardown: everything Canopy made first, then the host's objects ----
    vkDeviceWaitIdle(device);
    canopy::destroyLightPass(pass);
    canopy::destroyContext(context);
    vkDestroyFence(device, fence, nullptr);
    vkDestroyCommandPool(device, pool, nullptr);
    vkDestroyBuffer(device, readback, nullptr);
    vkFreeMemory(device, readbackMemory, nullptr);
    vkDestroyDevice(device, nullptr);
    if (messenger) vkDestroyDebugUtilsMessengerEXT(instance, messenger, nullptr);
    vkDestroyInstance(instance, nullptr);
    if (gValidationErrors > 0) {
        std::fprintf(stderr, "host_integration: %d validation error(s)\n", gValidationErrors);
        return 1;
    }
    return status;
}
