// The host contract, shown end to end by a minimal engine-style host (docs/integration.md's
// walkthrough is this file: its code blocks are the regions marked [walkthrough:NAME] below, and
// ctest's integration_walkthrough fails when the two differ):
//   * the HOST creates the instance, device and queue (plain volk here), and owns the command
//     pool, command buffers, fences and every submission;
//   * it hands Canopy its handles and proc-addr functions (canopy::ContextDesc);
//   * it owns the tree's vertex, index and transform buffers; Canopy reads them in place
//     (canopy::createFoliageMesh from host buffers, FoliageDraw::transformBuffer);
//   * it makes one instanced light pass per light (a sun and a spot) and, each frame, records
//     canopy::recordLightPassFrame for each into ITS OWN command buffer, outside any rendering
//     scope, with the state it wants each map left in (LightPassFrame::consumer); then draws the
//     four trees with its own shaders, whose fragment stage shades the leaves from both maps
//     through Canopy's include (shaders/host_leaves.frag, glsl/canopy_lights.glsl), and submits.
//     Canopy never begins, ends or submits anything.
// Exits non-zero on any failure (and on any validation error when the layer is installed).
// `--dump-maps FILE` also writes both light maps of the last frame and their matrices, which
// ctest/test_host_integration.cpp checks against an independent ray cast of the same scene.
#include "demo_forest.h"
#include "host_leaves_frag.h"
#include "host_leaves_vert.h"

#include <canopy/canopy.h>
#include <canopy/scene.h>

#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <volk.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>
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
// in between, so its set-up, readback buffer, barriers and graphics pipeline repeat VulkanHost's (and
// samples/common/pipeline_builder.cpp's) by design (the pairs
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

// ---- host-owned memory: buffers the host maps, images its own passes draw into ----
uint32_t findMemoryType(const Engine& e, uint32_t typeBits, VkMemoryPropertyFlags wanted) {
    VkPhysicalDeviceMemoryProperties memProps{};
    vkGetPhysicalDeviceMemoryProperties(e.gpu, &memProps);
    for (uint32_t i = 0; i < memProps.memoryTypeCount; ++i)
        if ((typeBits & (1u << i)) && (memProps.memoryTypes[i].propertyFlags & wanted) == wanted) return i;
    return UINT32_MAX;
}

bool allocateMemory(const Engine& e, const VkMemoryRequirements& req, VkMemoryPropertyFlags wanted, VkDeviceMemory* out) {
    VkMemoryAllocateInfo mai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    mai.allocationSize = req.size;
    mai.memoryTypeIndex = findMemoryType(e, req.memoryTypeBits, wanted);
    return mai.memoryTypeIndex != UINT32_MAX && vkAllocateMemory(e.device, &mai, nullptr, out) == VK_SUCCESS;
}

// A buffer in host-visible, coherent memory, mapped for its whole life. The example writes its
// geometry once through the mapping (an engine would upload to device-local memory); the submission
// that follows makes those host writes visible to the device, so the barrier canopy.h asks for after
// a device-side write (above HostVertexAttribute) is not needed for them.
struct HostBuffer {
    VkBuffer buffer = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    void* mapped = nullptr;
};

bool createHostBuffer(const Engine& e, VkDeviceSize bytes, VkBufferUsageFlags usage, HostBuffer* out) {
    VkBufferCreateInfo bci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    bci.size = bytes;
    bci.usage = usage;
    if (vkCreateBuffer(e.device, &bci, nullptr, &out->buffer) != VK_SUCCESS) return false;
    VkMemoryRequirements req{};
    vkGetBufferMemoryRequirements(e.device, out->buffer, &req);
    if (!allocateMemory(e, req, VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT, &out->memory))
        return false;
    vkBindBufferMemory(e.device, out->buffer, out->memory, 0);
    return vkMapMemory(e.device, out->memory, 0, VK_WHOLE_SIZE, 0, &out->mapped) == VK_SUCCESS;
}

void destroyHostBuffer(const Engine& e, HostBuffer* b) {
    if (b->buffer) vkDestroyBuffer(e.device, b->buffer, nullptr);
    if (b->memory) vkFreeMemory(e.device, b->memory, nullptr);
    *b = HostBuffer{};
}

struct HostImage {
    VkImage image = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    VkImageView view = VK_NULL_HANDLE;
};

bool createHostImage(const Engine& e, VkFormat format, VkImageUsageFlags usage, VkImageAspectFlags aspect, HostImage* out) {
    VkImageCreateInfo ici{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
    ici.imageType = VK_IMAGE_TYPE_2D;
    ici.format = format;
    ici.extent = {host_demo::kImageWidth, host_demo::kImageHeight, 1};
    ici.mipLevels = ici.arrayLayers = 1;
    ici.samples = VK_SAMPLE_COUNT_1_BIT;
    ici.usage = usage;
    if (vkCreateImage(e.device, &ici, nullptr, &out->image) != VK_SUCCESS) return false;
    VkMemoryRequirements req{};
    vkGetImageMemoryRequirements(e.device, out->image, &req);
    if (!allocateMemory(e, req, 0, &out->memory)) return false;
    vkBindImageMemory(e.device, out->image, out->memory, 0);
    VkImageViewCreateInfo vci{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    vci.image = out->image;
    vci.viewType = VK_IMAGE_VIEW_TYPE_2D;
    vci.format = format;
    vci.subresourceRange = {aspect, 0, 1, 0, 1};
    return vkCreateImageView(e.device, &vci, nullptr, &out->view) == VK_SUCCESS;
}

void destroyHostImage(const Engine& e, HostImage* image) {
    if (image->view) vkDestroyImageView(e.device, image->view, nullptr);
    if (image->image) vkDestroyImage(e.device, image->image, nullptr);
    if (image->memory) vkFreeMemory(e.device, image->memory, nullptr);
    *image = HostImage{};
}

// ---- the forest: one tree asset in the host's buffers, four instances of it ----
// The host's vertex: Canopy reads the position and the opacity (its count weight) from this one
// interleaved buffer; the host's own vertex stage reads the position.
struct HostVertex {
    float position[3];
    float opacity;  // 1 - the leaf's transparency
};

struct Forest {
    HostBuffer vertices, indices, transforms;
    uint32_t indexCount = 0;
    float objectMin[3] = {0.f, 0.f, 0.f}, objectMax[3] = {0.f, 0.f, 0.f};
    float worldMin[3] = {0.f, 0.f, 0.f}, worldMax[3] = {0.f, 0.f, 0.f};  // every instance's box
};

// The host's box of every instance: the object box's corners through each transform.
void boundInstances(Forest* forest) {
    std::fill(forest->worldMin, forest->worldMin + 3, INFINITY);
    std::fill(forest->worldMax, forest->worldMax + 3, -INFINITY);
    for (const host_demo::Placement& placement : host_demo::kPlacements) {
        const std::array<float, 12> m = host_demo::instanceTransform(placement);
        for (int corner = 0; corner < 8; ++corner) {
            const float p[3] = {(corner & 1) ? forest->objectMax[0] : forest->objectMin[0],
                                (corner & 2) ? forest->objectMax[1] : forest->objectMin[1],
                                (corner & 4) ? forest->objectMax[2] : forest->objectMin[2]};
            for (int row = 0; row < 3; ++row) {
                const float w = m[row * 4] * p[0] + m[row * 4 + 1] * p[1] + m[row * 4 + 2] * p[2] + m[row * 4 + 3];
                forest->worldMin[row] = std::fmin(forest->worldMin[row], w);
                forest->worldMax[row] = std::fmax(forest->worldMax[row], w);
            }
        }
    }
}

// Fills the host's buffers from the procedural tree (foliage only: every triangle is a leaf's).
bool createForest(const Engine& e, Forest* forest) {
    const canopy::scene::CanopyGeometry tree =
        canopy::scene::buildCanopyGeometry(canopy::scene::makeProceduralTree(host_demo::treeParams()), false);
    const size_t vertexCount = tree.positions.size() / 3;
    forest->indexCount = uint32_t(tree.indices.size());
    const VkBufferUsageFlags vertexUsage = VK_BUFFER_USAGE_VERTEX_BUFFER_BIT;
    if (!createHostBuffer(e, vertexCount * sizeof(HostVertex), vertexUsage, &forest->vertices) ||
        !createHostBuffer(e, tree.indices.size() * sizeof(uint32_t), VK_BUFFER_USAGE_INDEX_BUFFER_BIT, &forest->indices) ||
        !createHostBuffer(e, host_demo::kInstanceCount * 48, vertexUsage, &forest->transforms))
        return false;
    std::fill(forest->objectMin, forest->objectMin + 3, INFINITY);
    std::fill(forest->objectMax, forest->objectMax + 3, -INFINITY);
    auto* vertices = static_cast<HostVertex*>(forest->vertices.mapped);
    for (size_t v = 0; v < vertexCount; ++v) {
        for (int axis = 0; axis < 3; ++axis) {
            vertices[v].position[axis] = tree.positions[v * 3 + axis];
            forest->objectMin[axis] = std::fmin(forest->objectMin[axis], tree.positions[v * 3 + axis]);
            forest->objectMax[axis] = std::fmax(forest->objectMax[axis], tree.positions[v * 3 + axis]);
        }
        vertices[v].opacity = 1.f - tree.leafTransparency[tree.leafIds[v] - 1];
    }
    std::memcpy(forest->indices.mapped, tree.indices.data(), tree.indices.size() * sizeof(uint32_t));
    auto* rows = static_cast<float*>(forest->transforms.mapped);
    for (uint32_t i = 0; i < host_demo::kInstanceCount; ++i) {
        const std::array<float, 12> m = host_demo::instanceTransform(host_demo::kPlacements[i]);
        std::memcpy(rows + i * 12, m.data(), sizeof(m));
    }
    boundInstances(forest);
    return true;
}

// [walkthrough:create-mesh]
// The tree asset as a Canopy foliage mesh read from the host's buffers in place (never copied):
// attributes by buffer, offset, stride and format, and an object-space box that holds every pose.
canopy::FoliageMesh* createMesh(canopy::Context* context, const Forest& forest) {
    canopy::FoliageMeshDesc desc;
    desc.source = canopy::GeometrySource::HostBuffers;
    desc.buffers.position = {forest.vertices.buffer, offsetof(HostVertex, position), sizeof(HostVertex),
                             VK_FORMAT_R32G32B32_SFLOAT};
    desc.buffers.opacity = {forest.vertices.buffer, offsetof(HostVertex, opacity), sizeof(HostVertex),
                            VK_FORMAT_R32_SFLOAT};
    desc.buffers.indexBuffer = forest.indices.buffer;
    desc.buffers.indexType = VK_INDEX_TYPE_UINT32;
    desc.buffers.indexCount = forest.indexCount;
    std::copy(forest.objectMin, forest.objectMin + 3, desc.buffers.boundsMin);
    std::copy(forest.objectMax, forest.objectMax + 3, desc.buffers.boundsMax);
    canopy::FoliageMesh* mesh = nullptr;
    return canopy::createFoliageMesh(context, desc, &mesh) == canopy::Result::Success ? mesh : nullptr;
}
// [/walkthrough]

// [walkthrough:create-passes]
// One instanced light pass per light: a pass is made for one light type. The sun's pass has one
// layer fitted to everything drawn (no camera to follow); the spot's one perspective layer holds
// its cone. This host waits for each frame's fence before recording the next: one frame in flight.
canopy::LightPass* createPass(canopy::Context* context, canopy::LightType type) {
    canopy::InstancedLightPassDesc desc;
    desc.width = desc.height = host_demo::kMapSize;
    desc.lightType = type;
    desc.cascadeCount = 1;
    desc.framesInFlight = 1;
    canopy::MemoryReport memory;
    if (canopy::queryInstancedLightPassMemory(context, desc, &memory) == canopy::Result::Success)
        std::printf("host_integration: %s pass will allocate %llu bytes in %u resources\n",
                    type == canopy::LightType::Spot ? "spot" : "sun", (unsigned long long)memory.totalBytes, memory.count);
    canopy::LightPass* pass = nullptr;
    return canopy::createInstancedLightPass(context, desc, &pass) == canopy::Result::Success ? pass : nullptr;
}
// [/walkthrough]

// ---- the host's own leaf shading: a pipeline over the same buffers, both maps bound ----
struct HostPush {
    glm::mat4 viewProj;
    glm::vec4 spotAxis;
};

struct MainPass {
    HostImage color, depth;
    VkDescriptorSetLayout setLayout = VK_NULL_HANDLE;
    VkDescriptorPool descriptorPool = VK_NULL_HANDLE;
    VkDescriptorSet set = VK_NULL_HANDLE;
    VkPipelineLayout layout = VK_NULL_HANDLE;
    VkPipeline pipeline = VK_NULL_HANDLE;
    HostBuffer sunBlock, spotBlock;  // each light's CascadeShadingBlock, copied in every frame
};

constexpr VkFormat kColorFormat = VK_FORMAT_R32G32B32A32_SFLOAT;
constexpr VkFormat kDepthFormat = VK_FORMAT_D32_SFLOAT;

bool createDescriptors(const Engine& e, MainPass* pass) {
    VkDescriptorSetLayoutBinding bindings[4]{};
    for (uint32_t b = 0; b < 4; ++b) {
        bindings[b].binding = b;
        bindings[b].descriptorCount = 1;
        bindings[b].stageFlags = VK_SHADER_STAGE_FRAGMENT_BIT;
        bindings[b].descriptorType = b % 2 == 0 ? VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER : VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
    }
    VkDescriptorSetLayoutCreateInfo lci{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    lci.bindingCount = 4;
    lci.pBindings = bindings;
    if (vkCreateDescriptorSetLayout(e.device, &lci, nullptr, &pass->setLayout) != VK_SUCCESS) return false;
    const VkDescriptorPoolSize sizes[2] = {{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 2}, {VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 2}};
    VkDescriptorPoolCreateInfo pci{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    pci.maxSets = 1;
    pci.poolSizeCount = 2;
    pci.pPoolSizes = sizes;
    if (vkCreateDescriptorPool(e.device, &pci, nullptr, &pass->descriptorPool) != VK_SUCCESS) return false;
    VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    ai.descriptorPool = pass->descriptorPool;
    ai.descriptorSetCount = 1;
    ai.pSetLayouts = &pass->setLayout;
    const VkBufferUsageFlags uniform = VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT;
    return vkAllocateDescriptorSets(e.device, &ai, &pass->set) == VK_SUCCESS &&
           createHostBuffer(e, sizeof(canopy::CascadeShadingBlock), uniform, &pass->sunBlock) &&
           createHostBuffer(e, sizeof(canopy::CascadeShadingBlock), uniform, &pass->spotBlock);
}

VkShaderModule createShader(const Engine& e, const uint32_t* code, size_t bytes) {
    VkShaderModuleCreateInfo sci{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    sci.codeSize = bytes;
    sci.pCode = code;
    VkShaderModule module = VK_NULL_HANDLE;
    vkCreateShaderModule(e.device, &sci, nullptr, &module);
    return module;
}

// Vertex binding 0: the host's vertices (position at offset 0); binding 1, per instance: the rows
// of the transform buffer Canopy reads too.
bool createPipeline(const Engine& e, MainPass* pass) {
    const VkPushConstantRange push{VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(HostPush)};
    VkPipelineLayoutCreateInfo lci{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    lci.setLayoutCount = 1;
    lci.pSetLayouts = &pass->setLayout;
    lci.pushConstantRangeCount = 1;
    lci.pPushConstantRanges = &push;
    if (vkCreatePipelineLayout(e.device, &lci, nullptr, &pass->layout) != VK_SUCCESS) return false;
    const VkShaderModule vert = createShader(e, host_leaves_vert, sizeof(host_leaves_vert));
    const VkShaderModule frag = createShader(e, host_leaves_frag, sizeof(host_leaves_frag));
    const float transparency = host_demo::kLeafTransparency;
    const VkSpecializationMapEntry entry{0, 0, sizeof(float)};
    const VkSpecializationInfo spec{1, &entry, sizeof(float), &transparency};
    VkPipelineShaderStageCreateInfo stages[2]{{VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO},
                                              {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO}};
    stages[0].stage = VK_SHADER_STAGE_VERTEX_BIT;
    stages[0].module = vert;
    stages[0].pName = "main";
    stages[1].stage = VK_SHADER_STAGE_FRAGMENT_BIT;
    stages[1].module = frag;
    stages[1].pName = "main";
    stages[1].pSpecializationInfo = &spec;
    const VkVertexInputBindingDescription vertexBindings[2] = {{0, sizeof(HostVertex), VK_VERTEX_INPUT_RATE_VERTEX},
                                                               {1, 48, VK_VERTEX_INPUT_RATE_INSTANCE}};
    const VkVertexInputAttributeDescription attributes[4] = {{0, 0, VK_FORMAT_R32G32B32_SFLOAT, 0},
                                                             {1, 1, VK_FORMAT_R32G32B32A32_SFLOAT, 0},
                                                             {2, 1, VK_FORMAT_R32G32B32A32_SFLOAT, 16},
                                                             {3, 1, VK_FORMAT_R32G32B32A32_SFLOAT, 32}};
    VkPipelineVertexInputStateCreateInfo vi{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
    vi.vertexBindingDescriptionCount = 2;
    vi.pVertexBindingDescriptions = vertexBindings;
    vi.vertexAttributeDescriptionCount = 4;
    vi.pVertexAttributeDescriptions = attributes;
    VkPipelineInputAssemblyStateCreateInfo ia{VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
    ia.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
    VkPipelineViewportStateCreateInfo vp{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
    vp.viewportCount = vp.scissorCount = 1;
    VkPipelineRasterizationStateCreateInfo rs{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
    rs.cullMode = VK_CULL_MODE_NONE;  // leaves are two-sided cards
    rs.lineWidth = 1.f;
    VkPipelineMultisampleStateCreateInfo ms{VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
    ms.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
    VkPipelineDepthStencilStateCreateInfo ds{VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO};
    ds.depthTestEnable = ds.depthWriteEnable = VK_TRUE;
    ds.depthCompareOp = VK_COMPARE_OP_LESS;
    VkPipelineColorBlendAttachmentState blend{};
    blend.colorWriteMask = 0xF;
    VkPipelineColorBlendStateCreateInfo cb{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
    cb.attachmentCount = 1;
    cb.pAttachments = &blend;
    const VkDynamicState dynamic[2] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
    VkPipelineDynamicStateCreateInfo dyn{VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO};
    dyn.dynamicStateCount = 2;
    dyn.pDynamicStates = dynamic;
    VkPipelineRenderingCreateInfo rendering{VK_STRUCTURE_TYPE_PIPELINE_RENDERING_CREATE_INFO};
    rendering.colorAttachmentCount = 1;
    rendering.pColorAttachmentFormats = &kColorFormat;
    rendering.depthAttachmentFormat = kDepthFormat;
    // In the order of VkGraphicsPipelineCreateInfo's members: no tessellation, dynamic rendering (no render pass).
    const VkGraphicsPipelineCreateInfo gci{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO,
                                           &rendering, 0, 2, stages, &vi, &ia, nullptr, &vp, &rs, &ms, &ds, &cb, &dyn,
                                           pass->layout, VK_NULL_HANDLE, 0, VK_NULL_HANDLE, -1};
    const bool made = vert && frag &&
                      vkCreateGraphicsPipelines(e.device, VK_NULL_HANDLE, 1, &gci, nullptr, &pass->pipeline) == VK_SUCCESS;
    if (vert) vkDestroyShaderModule(e.device, vert, nullptr);
    if (frag) vkDestroyShaderModule(e.device, frag, nullptr);
    return made;
}

bool createMainPass(const Engine& e, MainPass* pass) {
    return createHostImage(e, kColorFormat, VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                           VK_IMAGE_ASPECT_COLOR_BIT, &pass->color) &&
           createHostImage(e, kDepthFormat, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT, VK_IMAGE_ASPECT_DEPTH_BIT,
                           &pass->depth) &&
           createDescriptors(e, pass) && createPipeline(e, pass);
}

void destroyMainPass(const Engine& e, MainPass* pass) {
    if (pass->pipeline) vkDestroyPipeline(e.device, pass->pipeline, nullptr);
    if (pass->layout) vkDestroyPipelineLayout(e.device, pass->layout, nullptr);
    if (pass->descriptorPool) vkDestroyDescriptorPool(e.device, pass->descriptorPool, nullptr);
    if (pass->setLayout) vkDestroyDescriptorSetLayout(e.device, pass->setLayout, nullptr);
    destroyHostBuffer(e, &pass->sunBlock);
    destroyHostBuffer(e, &pass->spotBlock);
    destroyHostImage(e, &pass->color);
    destroyHostImage(e, &pass->depth);
}

// [walkthrough:bind-maps]
// After recording a light pass, the host copies its shading block (matrices, decode, the spot's
// position and cone) into its own uniform buffer and binds the map's array view with Canopy's
// sampler in the layout the record left it in.
void bindLightMap(const Engine& e, const MainPass& pass, canopy::LightPass* light, const HostBuffer& block,
                  uint32_t mapBinding) {
    const canopy::LightCascadesInfo info = canopy::lightCascadesInfo(light);
    std::memcpy(block.mapped, &info.shading, sizeof(info.shading));
    const VkDescriptorImageInfo image{info.sampler, info.arrayView, info.layout};
    const VkDescriptorBufferInfo buffer{block.buffer, 0, sizeof(info.shading)};
    const VkWriteDescriptorSet writes[2] = {
        {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, nullptr, pass.set, mapBinding, 0, 1, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER,
         &image, nullptr, nullptr},
        {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET, nullptr, pass.set, mapBinding + 1, 0, 1, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER,
         nullptr, &buffer, nullptr}};
    vkUpdateDescriptorSets(e.device, 2, writes, 0, nullptr);
}
// [/walkthrough]

void imageBarrier(VkCommandBuffer cmd, VkImage image, VkImageAspectFlags aspect, const canopy::ImageState& from,
                  const canopy::ImageState& to) {
    const VkImageMemoryBarrier2 b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER_2, nullptr, from.stage, from.access, to.stage, to.access,
                                  from.layout, to.layout, VK_QUEUE_FAMILY_IGNORED, VK_QUEUE_FAMILY_IGNORED, image,
                                  {aspect, 0, 1, 0, 1}};
    VkDependencyInfo dep{VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
    dep.imageMemoryBarrierCount = 1;
    dep.pImageMemoryBarriers = &b;
    vkCmdPipelineBarrier2(cmd, &dep);
}

HostPush cameraPush() {
    const glm::mat4 view = glm::lookAt(glm::vec3(0.f, 5.f, 16.f), glm::vec3(0.f, 3.5f, 0.f), glm::vec3(0.f, 1.f, 0.f));
    glm::mat4 projection =
        glm::perspectiveRH_ZO(glm::radians(50.f), float(host_demo::kImageWidth) / float(host_demo::kImageHeight), 0.1f, 100.f);
    projection[1][1] *= -1.f;  // Vulkan's clip space: y down
    const canopy::LightDesc spot = host_demo::spotLight();
    return {projection * view, glm::vec4(glm::normalize(glm::vec3(spot.direction[0], spot.direction[1], spot.direction[2])), 0.f)};
}

// The host's main pass: the four trees from its buffers, shaded by its fragment shader.
void recordMainPass(VkCommandBuffer cmd, const MainPass& pass, const Forest& forest) {
    const canopy::ImageState undefinedColor{VK_IMAGE_LAYOUT_UNDEFINED, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                                            VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT};
    const canopy::ImageState colorTarget{VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                                         VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT};
    const VkPipelineStageFlags2 depthStages =
        VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT;
    const canopy::ImageState undefinedDepth{VK_IMAGE_LAYOUT_UNDEFINED, depthStages, VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT};
    const canopy::ImageState depthTarget{VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL, depthStages,
                                         VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT};
    imageBarrier(cmd, pass.color.image, VK_IMAGE_ASPECT_COLOR_BIT, undefinedColor, colorTarget);
    imageBarrier(cmd, pass.depth.image, VK_IMAGE_ASPECT_DEPTH_BIT, undefinedDepth, depthTarget);
    VkRenderingAttachmentInfo color{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
    color.imageView = pass.color.view;
    color.imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
    color.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
    color.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
    VkRenderingAttachmentInfo depth{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
    depth.imageView = pass.depth.view;
    depth.imageLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
    depth.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
    depth.storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
    depth.clearValue.depthStencil = {1.f, 0};
    VkRenderingInfo rendering{VK_STRUCTURE_TYPE_RENDERING_INFO};
    rendering.renderArea = {{0, 0}, {host_demo::kImageWidth, host_demo::kImageHeight}};
    rendering.layerCount = 1;
    rendering.colorAttachmentCount = 1;
    rendering.pColorAttachments = &color;
    rendering.pDepthAttachment = &depth;
    vkCmdBeginRendering(cmd, &rendering);
    // Canopy's records left the pipeline, descriptor and push state undefined: bind everything.
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pass.pipeline);
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pass.layout, 0, 1, &pass.set, 0, nullptr);
    const HostPush push = cameraPush();
    vkCmdPushConstants(cmd, pass.layout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(push), &push);
    const VkViewport viewport{0.f, 0.f, float(host_demo::kImageWidth), float(host_demo::kImageHeight), 0.f, 1.f};
    const VkRect2D scissor{{0, 0}, {host_demo::kImageWidth, host_demo::kImageHeight}};
    vkCmdSetViewport(cmd, 0, 1, &viewport);
    vkCmdSetScissor(cmd, 0, 1, &scissor);
    const VkBuffer buffers[2] = {forest.vertices.buffer, forest.transforms.buffer};
    const VkDeviceSize offsets[2] = {0, 0};
    vkCmdBindVertexBuffers(cmd, 0, 2, buffers, offsets);
    vkCmdBindIndexBuffer(cmd, forest.indices.buffer, 0, VK_INDEX_TYPE_UINT32);
    vkCmdDrawIndexed(cmd, forest.indexCount, host_demo::kInstanceCount, 0, 0, 0);
    vkCmdEndRendering(cmd);
}

// ---- the last frame's readback: both maps and the image, for the checks ----
struct Readback {
    HostBuffer sunMap, spotMap, image;
};

constexpr VkDeviceSize kMapBytes = VkDeviceSize(host_demo::kMapSize) * host_demo::kMapSize * 16;
constexpr VkDeviceSize kImageBytes = VkDeviceSize(host_demo::kImageWidth) * host_demo::kImageHeight * 16;

bool createReadback(const Engine& e, Readback* r) {
    return createHostBuffer(e, kMapBytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, &r->sunMap) &&
           createHostBuffer(e, kMapBytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, &r->spotMap) &&
           createHostBuffer(e, kImageBytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, &r->image);
}

void copyImage(VkCommandBuffer cmd, VkImage image, VkExtent2D extent, const HostBuffer& to) {
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {extent.width, extent.height, 1};
    vkCmdCopyImageToBuffer(cmd, image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, to.buffer, 1, &region);
}

// After the main pass of the last frame (no light pass is recorded after it, so the host may move
// the maps out of the consumer state Canopy left them in): copy both maps and the image out.
void recordReadback(VkCommandBuffer cmd, const MainPass& pass, canopy::LightPass* sun, canopy::LightPass* spot,
                    const Readback& r) {
    const canopy::ImageState sampled{VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                                     VK_ACCESS_2_SHADER_SAMPLED_READ_BIT};
    const canopy::ImageState copySource{VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_PIPELINE_STAGE_2_COPY_BIT,
                                        VK_ACCESS_2_TRANSFER_READ_BIT};
    const canopy::ImageState colorTarget{VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                                         VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT};
    const canopy::LightCascadesInfo sunInfo = canopy::lightCascadesInfo(sun), spotInfo = canopy::lightCascadesInfo(spot);
    imageBarrier(cmd, sunInfo.image, VK_IMAGE_ASPECT_COLOR_BIT, sampled, copySource);
    imageBarrier(cmd, spotInfo.image, VK_IMAGE_ASPECT_COLOR_BIT, sampled, copySource);
    imageBarrier(cmd, pass.color.image, VK_IMAGE_ASPECT_COLOR_BIT, colorTarget, copySource);
    copyImage(cmd, sunInfo.image, sunInfo.extent, r.sunMap);
    copyImage(cmd, spotInfo.image, spotInfo.extent, r.spotMap);
    copyImage(cmd, pass.color.image, {host_demo::kImageWidth, host_demo::kImageHeight}, r.image);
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

struct Scene {
    Forest forest;
    canopy::FoliageMesh* mesh = nullptr;
    canopy::LightPass* sun = nullptr;
    canopy::LightPass* spot = nullptr;
    MainPass main;
    Readback readback;
};

// [walkthrough:record-frame]
// Everything that changes per frame goes into one LightPassFrame per light: the light, the draws
// (here one: the mesh, four instances from the host's transform buffer, the box that holds them all)
// and the state the map is left in for the host's fragment shader.
bool recordLightPasses(VkCommandBuffer cmd, const Scene& scene, uint32_t frame) {
    canopy::FoliageDraw draw;
    draw.mesh = scene.mesh;
    draw.instanceCount = host_demo::kInstanceCount;
    draw.transformBuffer = scene.forest.transforms.buffer;
    draw.transformStride = 48;
    std::copy(scene.forest.worldMin, scene.forest.worldMin + 3, draw.worldBoundsMin);
    std::copy(scene.forest.worldMax, scene.forest.worldMax + 3, draw.worldBoundsMax);
    canopy::LightPassFrame lightFrame;
    lightFrame.draws = &draw;
    lightFrame.drawCount = 1;
    lightFrame.consumer = {VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT,
                           VK_ACCESS_2_SHADER_SAMPLED_READ_BIT};
    lightFrame.light = host_demo::sunLight(frame);
    if (canopy::recordLightPassFrame(scene.sun, cmd, lightFrame) != canopy::Result::Success) return false;
    lightFrame.light = host_demo::spotLight();
    return canopy::recordLightPassFrame(scene.spot, cmd, lightFrame) == canopy::Result::Success;
}
// [/walkthrough]

// ---- one frame: the host's command buffer, fence and submit; Canopy only records ----
// [walkthrough:frame]
bool runFrame(const Engine& e, Scene& scene, uint32_t frame, bool last) {
    vkWaitForFences(e.device, 1, &e.fence, VK_TRUE, UINT64_MAX);  // the previous frame is done with everything
    vkResetFences(e.device, 1, &e.fence);
    vkResetCommandBuffer(e.cmd, 0);
    VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    vkBeginCommandBuffer(e.cmd, &begin);
    const bool recorded = recordLightPasses(e.cmd, scene, frame);
    if (recorded) {
        bindLightMap(e, scene.main, scene.sun, scene.main.sunBlock, 0);
        bindLightMap(e, scene.main, scene.spot, scene.main.spotBlock, 2);
        recordMainPass(e.cmd, scene.main, scene.forest);
        if (last) recordReadback(e.cmd, scene.main, scene.sun, scene.spot, scene.readback);
    }
    vkEndCommandBuffer(e.cmd);
    if (!recorded) return refuse("canopy::recordLightPassFrame refused the frame");
    VkCommandBufferSubmitInfo cbsi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_SUBMIT_INFO};
    cbsi.commandBuffer = e.cmd;
    VkSubmitInfo2 submit{VK_STRUCTURE_TYPE_SUBMIT_INFO_2};
    submit.commandBufferInfoCount = 1;
    submit.pCommandBufferInfos = &cbsi;
    if (vkQueueSubmit2(e.queue, 1, &submit, e.fence) != VK_SUCCESS) return refuse("vkQueueSubmit2 failed");
    return true;
}
// [/walkthrough]

// What the last frame's image shows: leaves drawn, each light lighting some and leaving some in
// the shadow of the others (false, naming what is wrong, otherwise).
bool checkImage(const Readback& r) {
    const float* texels = static_cast<const float*>(r.image.mapped);
    size_t leaves = 0, sunLit = 0, sunShadowed = 0, spotLit = 0, spotShadowed = 0;
    for (size_t i = 0; i < size_t(host_demo::kImageWidth) * host_demo::kImageHeight; ++i) {
        const float sunV = texels[i * 4], spotV = texels[i * 4 + 1];
        if (!(texels[i * 4 + 2] > 0.5f)) continue;
        if (!std::isfinite(sunV) || !std::isfinite(spotV)) return refuse("a leaf pixel's light term is not finite");
        ++leaves;
        sunLit += sunV > 0.9f;
        sunShadowed += sunV < 0.1f;
        spotLit += spotV > 0.9f;
        spotShadowed += spotV < 0.1f;
    }
    std::printf("host_integration: %zu leaf pixels; sun: %zu lit, %zu shadowed; spot: %zu lit, %zu shadowed\n", leaves,
                sunLit, sunShadowed, spotLit, spotShadowed);
    const size_t least = leaves / 50;  // 2 % of the leaves
    if (leaves < 1000) return refuse("the main pass drew fewer than 1000 leaf pixels");
    if (sunLit < least || sunShadowed < least) return refuse("the sun lights all leaves alike");
    if (spotLit < least || spotShadowed < least) return refuse("the spot lights all leaves alike");
    return true;
}

// The dump ctest/test_host_integration.cpp reads: per map its LightType, size, the double
// world -> light matrix (column-major) and its RGBA32F texels.
bool dumpMaps(const char* path, const Scene& scene) {
    FILE* file = std::fopen(path, "wb");
    if (!file) return refuse((std::string("cannot write ") + path).c_str());
    bool ok = true;
    const std::pair<canopy::LightPass*, const HostBuffer*> maps[2] = {{scene.sun, &scene.readback.sunMap},
                                                                     {scene.spot, &scene.readback.spotMap}};
    for (const auto& [pass, texels] : maps) {
        const canopy::LightCascadesInfo info = canopy::lightCascadesInfo(pass);
        const uint32_t header[3] = {uint32_t(info.shading.selection[3] + 0.5f), info.extent.width, info.extent.height};
        ok = ok && std::fwrite(header, sizeof(header), 1, file) == 1 &&
             std::fwrite(info.cascades[0].worldToLightPrecise, sizeof(double) * 16, 1, file) == 1 &&
             std::fwrite(texels->mapped, kMapBytes, 1, file) == 1;
    }
    ok = (std::fclose(file) == 0) && ok;
    if (!ok) std::remove(path);
    return ok || refuse((std::string("cannot write ") + path).c_str());
}

// ---- teardown: everything Canopy made first, then the host's objects ----
void teardown(Engine& e, canopy::Context* context, Scene& scene) {
    if (e.device) vkDeviceWaitIdle(e.device);
    if (scene.sun) canopy::destroyLightPass(scene.sun);
    if (scene.spot) canopy::destroyLightPass(scene.spot);
    if (scene.mesh) canopy::destroyFoliageMesh(scene.mesh);
    if (context) canopy::destroyContext(context);
    if (e.device) {
        destroyMainPass(e, &scene.main);
        for (HostBuffer* b : {&scene.forest.vertices, &scene.forest.indices, &scene.forest.transforms,
                              &scene.readback.sunMap, &scene.readback.spotMap, &scene.readback.image})
            destroyHostBuffer(e, b);
        if (e.fence) vkDestroyFence(e.device, e.fence, nullptr);
        if (e.pool) vkDestroyCommandPool(e.device, e.pool, nullptr);
        vkDestroyDevice(e.device, nullptr);
    }
    if (e.messenger) vkDestroyDebugUtilsMessengerEXT(e.instance, e.messenger, nullptr);
    if (e.instance) vkDestroyInstance(e.instance, nullptr);
}

// The forest, its mesh, both passes, the host's main pass and three frames; 0 when the last frame looks right.
int drive(Engine& e, canopy::Context* context, Scene& scene, const char* dumpPath) {
    if (!createForest(e, &scene.forest)) return die("cannot create the host's vertex, index and transform buffers");
    if (!(scene.mesh = createMesh(context, scene.forest))) return die("canopy::createFoliageMesh failed");
    if (!(scene.sun = createPass(context, canopy::LightType::Directional)) ||
        !(scene.spot = createPass(context, canopy::LightType::Spot)))
        return die("canopy::createInstancedLightPass failed");
    if (!createMainPass(e, &scene.main)) return die("cannot create the host's main pass");
    if (!createReadback(e, &scene.readback)) return die("no host-visible memory for the readback");
    createFrameObjects(&e);
    for (uint32_t frame = 0; frame < host_demo::kFrames; ++frame)
        if (!runFrame(e, scene, frame, frame + 1 == host_demo::kFrames)) return 1;
    vkWaitForFences(e.device, 1, &e.fence, VK_TRUE, UINT64_MAX);
    for (canopy::LightPass* pass : {scene.sun, scene.spot}) {
        const canopy::LightCascade& layer = canopy::lightCascadesInfo(pass).cascades[0];
        std::printf("host_integration: %s map: %u instances in %u draw(s)\n", pass == scene.sun ? "sun" : "spot",
                    layer.instancesDrawn, layer.drawsRecorded);
    }
    if (!checkImage(scene.readback)) return 1;
    return dumpPath && !dumpMaps(dumpPath, scene) ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
    const char* dumpPath = nullptr;
    if (argc == 3 && std::strcmp(argv[1], "--dump-maps") == 0) dumpPath = argv[2];
    else if (argc != 1) return die("usage: canopy_host_integration [--dump-maps FILE]");
    if (volkInitialize() != VK_SUCCESS) return die("no Vulkan loader");
    Engine engine;
    canopy::Context* context = nullptr;
    Scene scene;
    int status = 0;
    if (!createInstance(&engine)) status = die("vkCreateInstance failed");
    else if (!pickDevice(&engine)) status = die("no Vulkan 1.3 device");
    else if (engine.family == UINT32_MAX) status = die("no graphics+compute queue family");
    else if (!createDevice(&engine)) status = die("vkCreateDevice failed");
    else if (!(context = handToCanopy(engine))) status = die("canopy::createContext refused the device");
    if (status == 0) {
        std::printf("host_integration: device %s\n", engine.props.deviceName);
        status = drive(engine, context, scene, dumpPath);
    }
    teardown(engine, context, scene);
    if (gValidationErrors > 0) {
        std::fprintf(stderr, "host_integration: %d validation error(s)\n", gValidationErrors);
        return 1;
    }
    return status;
}
