// The host contract, shown end to end by a minimal engine-style host:
//   * the HOST creates the instance, device and queue (plain volk here), and owns the command
//     pool, command buffers, fences and every submission;
//   * it hands Canopy its handles and proc-addr functions (canopy::ContextDesc);
//   * each frame it records canopy::recordLightPass into ITS OWN command buffer, outside any
//     rendering scope, telling Canopy the state it wants the light map in (ImageState), then adds
//     its own commands and submits. Canopy never begins, ends or submits anything.
// Prints the light map statistics of the last frame; exits non-zero on any failure (and on any
// validation error when CANOPY_VALIDATION=1 and the layer is installed). main() reads as the
// sequence: instance -> device -> hand it to Canopy -> light pass -> frame loop -> teardown.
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

bool refuse(const char* what) {
    die(what);
    return false;
}

// ---- the engine's own Vulkan set-up ----
// Written out with plain volk on purpose, although samples/common/vulkan_host.cpp (and, inside
// Canopy, module/core/vk_resources.cpp) do the same: this file shows the whole contract (what the
// host creates, enables, hands over and records around Canopy's commands) without the sample host
// in between, so its set-up, readback buffer and barriers repeat VulkanHost's by design (the pairs
// `duplicates` lists between this file and those two are intended; no other samples/ file repeats module/).

// Everything the engine owns; the feature chain stays alive (and in place) for ContextDesc.
struct Engine {
    bool validation = false;
    VkInstance instance = VK_NULL_HANDLE;
    VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
    VkPhysicalDevice gpu = VK_NULL_HANDLE;
    VkPhysicalDeviceProperties props{};
    uint32_t family = UINT32_MAX;
    VkPhysicalDeviceVulkan13Features f13{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES};
    VkPhysicalDeviceVulkan12Features f12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
    VkPhysicalDeviceFeatures2 features{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
    VkDevice device = VK_NULL_HANDLE;
    VkQueue queue = VK_NULL_HANDLE;
    VkCommandPool pool = VK_NULL_HANDLE;
    VkCommandBuffer cmd = VK_NULL_HANDLE;
    VkFence fence = VK_NULL_HANDLE;
};

bool createInstance(Engine* e) {
    const char* validationEnv = std::getenv("CANOPY_VALIDATION");
    e->validation = (!validationEnv || std::strcmp(validationEnv, "0") != 0) && hasLayer("VK_LAYER_KHRONOS_validation");
    const char* layer = "VK_LAYER_KHRONOS_validation";
    const char* debugExtension = VK_EXT_DEBUG_UTILS_EXTENSION_NAME;
    VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
    app.pApplicationName = "canopy-host-integration";
    app.apiVersion = VK_API_VERSION_1_3;
    VkInstanceCreateInfo ici{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    ici.pApplicationInfo = &app;
    ici.enabledLayerCount = e->validation ? 1 : 0;
    ici.ppEnabledLayerNames = &layer;
    ici.enabledExtensionCount = e->validation ? 1 : 0;
    ici.ppEnabledExtensionNames = &debugExtension;
    if (vkCreateInstance(&ici, nullptr, &e->instance) != VK_SUCCESS) return false;
    volkLoadInstanceOnly(e->instance);
    if (e->validation) {
        VkDebugUtilsMessengerCreateInfoEXT mci{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
        mci.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
        mci.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT;
        mci.pfnUserCallback = onDebugMessage;
        vkCreateDebugUtilsMessengerEXT(e->instance, &mci, nullptr, &e->messenger);
    }
    return true;
}

// The first Vulkan 1.3 device and a queue family with graphics and compute.
bool pickDevice(Engine* e) {
    uint32_t count = 0;
    vkEnumeratePhysicalDevices(e->instance, &count, nullptr);
    std::vector<VkPhysicalDevice> gpus(count);
    vkEnumeratePhysicalDevices(e->instance, &count, gpus.data());
    for (VkPhysicalDevice candidate : gpus) {
        vkGetPhysicalDeviceProperties(candidate, &e->props);
        if (e->props.apiVersion >= VK_API_VERSION_1_3) {
            e->gpu = candidate;
            break;
        }
    }
    if (!e->gpu) return false;
    vkGetPhysicalDeviceQueueFamilyProperties(e->gpu, &count, nullptr);
    std::vector<VkQueueFamilyProperties> families(count);
    vkGetPhysicalDeviceQueueFamilyProperties(e->gpu, &count, families.data());
    for (uint32_t i = 0; i < count && e->family == UINT32_MAX; ++i)
        if ((families[i].queueFlags & VK_QUEUE_GRAPHICS_BIT) && (families[i].queueFlags & VK_QUEUE_COMPUTE_BIT)) e->family = i;
    return true;
}

// The features Canopy checks (canopy::createContext names any that is missing):
// dynamicRendering, synchronization2, maintenance4 (1.3), hostQueryReset (1.2) when supported.
bool createDevice(Engine* e) {
    VkPhysicalDeviceVulkan13Features s13{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES};
    VkPhysicalDeviceVulkan12Features s12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES, &s13};
    VkPhysicalDeviceFeatures2 supported{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2, &s12};
    vkGetPhysicalDeviceFeatures2(e->gpu, &supported);
    e->f13.dynamicRendering = s13.dynamicRendering;
    e->f13.synchronization2 = s13.synchronization2;
    e->f13.maintenance4 = s13.maintenance4;
    e->f12.pNext = &e->f13;
    e->f12.hostQueryReset = s12.hostQueryReset;
    e->features.pNext = &e->f12;
    e->features.features.fragmentStoresAndAtomics = supported.features.fragmentStoresAndAtomics;
    const float priority = 1.f;
    VkDeviceQueueCreateInfo qci{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
    qci.queueFamilyIndex = e->family;
    qci.queueCount = 1;
    qci.pQueuePriorities = &priority;
    VkDeviceCreateInfo dci{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO, &e->features};
    dci.queueCreateInfoCount = 1;
    dci.pQueueCreateInfos = &qci;
    if (vkCreateDevice(e->gpu, &dci, nullptr, &e->device) != VK_SUCCESS) return false;
    volkLoadDevice(e->device);
    vkGetDeviceQueue(e->device, e->family, 0, &e->queue);
    return true;
}

// The host's pool, command buffer and fence for the frame loop.
void createFrameObjects(Engine* e) {
    VkCommandPoolCreateInfo pci{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    pci.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    pci.queueFamilyIndex = e->family;
    vkCreateCommandPool(e->device, &pci, nullptr, &e->pool);
    VkCommandBufferAllocateInfo cai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    cai.commandPool = e->pool;
    cai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    cai.commandBufferCount = 1;
    vkAllocateCommandBuffers(e->device, &cai, &e->cmd);
    VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    fci.flags = VK_FENCE_CREATE_SIGNALED_BIT;
    vkCreateFence(e->device, &fci, nullptr, &e->fence);
}

// ---- hand the device to Canopy ----
canopy::Context* handToCanopy(const Engine& e) {
    canopy::ContextDesc desc;
    desc.instance = e.instance;
    desc.physicalDevice = e.gpu;
    desc.device = e.device;
    desc.queueFamilyIndex = e.family;
    desc.getInstanceProcAddr = vkGetInstanceProcAddr;
    desc.getDeviceProcAddr = vkGetDeviceProcAddr;
    desc.enabledFeatures = &e.features;
    desc.messageCallback = onCanopyMessage;
    canopy::Context* context = nullptr;
    return canopy::createContext(desc, &context) == canopy::Result::Success ? context : nullptr;
}

// A light pass for a small procedural tree (an engine brings its own foliage).
canopy::LightPass* createTreeLightPass(canopy::Context* context) {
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
    return canopy::createLightPass(context, lpd, &pass) == canopy::Result::Success ? pass : nullptr;
}

// A host-visible buffer the host copies the last frame's map into, to inspect it.
struct Readback {
    VkBuffer buffer = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
};

bool createReadback(const Engine& e, VkDeviceSize bytes, Readback* out) {
    VkBufferCreateInfo bci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    bci.size = bytes;
    bci.usage = VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    vkCreateBuffer(e.device, &bci, nullptr, &out->buffer);
    VkMemoryRequirements req{};
    vkGetBufferMemoryRequirements(e.device, out->buffer, &req);
    VkPhysicalDeviceMemoryProperties memProps{};
    vkGetPhysicalDeviceMemoryProperties(e.gpu, &memProps);
    uint32_t memoryType = UINT32_MAX;
    const VkMemoryPropertyFlags wanted = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
    for (uint32_t i = 0; i < memProps.memoryTypeCount && memoryType == UINT32_MAX; ++i)
        if ((req.memoryTypeBits & (1u << i)) && (memProps.memoryTypes[i].propertyFlags & wanted) == wanted) memoryType = i;
    if (memoryType == UINT32_MAX) return false;
    VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    mai.allocationSize = req.size;
    mai.memoryTypeIndex = memoryType;
    if (vkAllocateMemory(e.device, &mai, nullptr, &out->memory) != VK_SUCCESS) return false;
    vkBindBufferMemory(e.device, out->buffer, out->memory, 0);
    return true;
}

// The host's commands after Canopy's on the last frame: copy the map out, make it visible to the host.
void recordMapCopy(VkCommandBuffer cmd, const canopy::LightMapInfo& info, const Readback& readback) {
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {info.extent.width, info.extent.height, 1};
    vkCmdCopyImageToBuffer(cmd, info.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, readback.buffer, 1, &region);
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

// ---- one frame: the host's command buffer, fence and submit; Canopy only records ----
bool runFrame(const Engine& e, canopy::LightPass* pass, int frame, bool last, const Readback& readback) {
    vkWaitForFences(e.device, 1, &e.fence, VK_TRUE, UINT64_MAX);  // the previous frame is done with the map
    vkResetFences(e.device, 1, &e.fence);
    // The sun moves a little every frame.
    const float angle = 0.3f + 0.1f * float(frame);
    canopy::DirectionalLight light;
    light.direction[0] = std::sin(angle);
    light.direction[1] = -1.f;
    light.direction[2] = 0.3f * std::cos(angle);
    if (canopy::setLight(pass, light) != canopy::Result::Success) return refuse("canopy::setLight failed");

    vkResetCommandBuffer(e.cmd, 0);
    VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    vkBeginCommandBuffer(e.cmd, &begin);
    // Where the host will use the map next: normally sampled by its materials; on the last frame
    // it copies it out for the statistics below.
    canopy::ImageState consumer;
    consumer.layout = last ? VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL : VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL;
    consumer.stage = last ? VK_PIPELINE_STAGE_2_COPY_BIT : VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT;
    consumer.access = last ? VK_ACCESS_2_TRANSFER_READ_BIT : VK_ACCESS_2_SHADER_SAMPLED_READ_BIT;
    const bool recorded = canopy::recordLightPass(pass, e.cmd, consumer) == canopy::Result::Success;
    if (last) recordMapCopy(e.cmd, canopy::lightMapInfo(pass), readback);
    vkEndCommandBuffer(e.cmd);
    if (!recorded) return refuse("recordLightPass failed");
    VkCommandBufferSubmitInfo cbsi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_SUBMIT_INFO};
    cbsi.commandBuffer = e.cmd;
    VkSubmitInfo2 submit{VK_STRUCTURE_TYPE_SUBMIT_INFO_2};
    submit.commandBufferInfoCount = 1;
    submit.pCommandBufferInfos = &cbsi;
    if (vkQueueSubmit2(e.queue, 1, &submit, e.fence) != VK_SUCCESS) return refuse("vkQueueSubmit2 failed");
    return true;
}

// The statistics of the map the last frame copied out; false when it is empty or inconsistent.
bool reportLightMap(const Engine& e, canopy::LightPass* pass, const Readback& readback, int frames) {
    const canopy::LightMapInfo info = canopy::lightMapInfo(pass);
    void* mapped = nullptr;
    vkMapMemory(e.device, readback.memory, 0, VK_WHOLE_SIZE, 0, &mapped);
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
    vkUnmapMemory(e.device, readback.memory);
    double ns = 0.0;
    const bool timed = canopy::readLightPassTiming(pass, &ns) == canopy::Result::Success;
    std::printf("host_integration: %d frames; light map %ux%u: %zu texels covered (%.1f%%), Zn min %.4f, Zf max %.4f, "
                "count max %.2f, mean %.2f; last light pass %s%.3f ms\n",
                frames, info.extent.width, info.extent.height, covered,
                100.0 * double(covered) / double(info.extent.width * info.extent.height), zNearMin, zFarMax, countMax,
                covered ? countSum / double(covered) : 0.0, timed ? "" : "(no timing) ", ns * 1e-6);
    if (covered == 0) return refuse("the light map is empty");
    if (!(zNearMin <= zFarMax)) return refuse("the light map has Zn > Zf everywhere");
    return true;
}

// ---- teardown: everything Canopy made first, then the host's objects ----
void teardown(Engine& e, canopy::Context* context, canopy::LightPass* pass, const Readback& readback) {
    if (e.device) vkDeviceWaitIdle(e.device);
    if (pass) canopy::destroyLightPass(pass);
    if (context) canopy::destroyContext(context);
    if (e.device) {
        if (e.fence) vkDestroyFence(e.device, e.fence, nullptr);
        if (e.pool) vkDestroyCommandPool(e.device, e.pool, nullptr);
        if (readback.buffer) vkDestroyBuffer(e.device, readback.buffer, nullptr);
        if (readback.memory) vkFreeMemory(e.device, readback.memory, nullptr);
        vkDestroyDevice(e.device, nullptr);
    }
    if (e.messenger) vkDestroyDebugUtilsMessengerEXT(e.instance, e.messenger, nullptr);
    if (e.instance) vkDestroyInstance(e.instance, nullptr);
}

// The light pass, its readback and four frames of a moving sun; 0 when the last map looks right.
int drive(Engine& e, canopy::Context* context, canopy::LightPass** pass, Readback* readback) {
    *pass = createTreeLightPass(context);
    if (!*pass) return die("canopy::createLightPass failed");
    const canopy::LightMapInfo info = canopy::lightMapInfo(*pass);
    if (!createReadback(e, VkDeviceSize(info.extent.width) * info.extent.height * 16, readback))
        return die("no host-visible memory for the readback");
    createFrameObjects(&e);
    const int frames = 4;
    for (int frame = 0; frame < frames; ++frame)
        if (!runFrame(e, *pass, frame, frame == frames - 1, *readback)) return 1;
    vkWaitForFences(e.device, 1, &e.fence, VK_TRUE, UINT64_MAX);
    return reportLightMap(e, *pass, *readback, frames) ? 0 : 1;
}

}  // namespace

int main() {
    if (volkInitialize() != VK_SUCCESS) return die("no Vulkan loader");
    Engine engine;
    canopy::Context* context = nullptr;
    canopy::LightPass* pass = nullptr;
    Readback readback;
    int status = 0;
    if (!createInstance(&engine)) status = die("vkCreateInstance failed");
    else if (!pickDevice(&engine)) status = die("no Vulkan 1.3 device");
    else if (engine.family == UINT32_MAX) status = die("no graphics+compute queue family");
    else if (!createDevice(&engine)) status = die("vkCreateDevice failed");
    else if (!(context = handToCanopy(engine))) status = die("canopy::createContext refused the device");
    if (status == 0) {
        std::printf("host_integration: device %s\n", engine.props.deviceName);
        status = drive(engine, context, &pass, &readback);
    }
    teardown(engine, context, pass, readback);
    if (gValidationErrors > 0) {
        std::fprintf(stderr, "host_integration: %d validation error(s)\n", gValidationErrors);
        return 1;
    }
    return status;
}
