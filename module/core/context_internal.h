// Internal: the Context object and the small Vulkan helpers every pass shares.
// Not installed; passes (bake_pass.cpp, light_pass.cpp, ...) include it.
#pragma once

#include <canopy/canopy.h>
#include <volk.h>

#include <cstdarg>
#include <cstdint>
#include <span>
#include <string>

namespace canopy {

struct InstanceFunctions {
    PFN_vkGetPhysicalDeviceProperties2 getPhysicalDeviceProperties2{};
    PFN_vkGetPhysicalDeviceFeatures2 getPhysicalDeviceFeatures2{};
    PFN_vkGetPhysicalDeviceFormatProperties getPhysicalDeviceFormatProperties{};
    PFN_vkGetPhysicalDeviceMemoryProperties getPhysicalDeviceMemoryProperties{};
    PFN_vkGetPhysicalDeviceQueueFamilyProperties getPhysicalDeviceQueueFamilyProperties{};
};

struct Context {
    ContextDesc desc{};
    VolkDeviceTable vk{};
    InstanceFunctions instance{};
    VkPhysicalDeviceProperties properties{};
    VkPhysicalDeviceMemoryProperties memoryProperties{};
    uint32_t timestampValidBits = 0;
    float timestampPeriodNs = 1.f;

    VkDevice device() const { return desc.device; }
    const VkAllocationCallbacks* allocator() const { return desc.allocator; }
    // printf-style message to the host's callback (if any).
    void message(MessageSeverity severity, const char* format, ...) const __attribute__((format(printf, 3, 4)));
};

// Host allocation through the host's VkAllocationCallbacks when given (else operator new), so
// allocation-failure injection covers Canopy's own objects too. Returns nullptr on failure.
void* hostAllocate(const Context* context, size_t bytes, size_t alignment) noexcept;
void hostFree(const Context* context, void* memory) noexcept;
template <class T, class... Args>
T* hostNew(const Context* context, Args&&... args) noexcept {
    void* memory = hostAllocate(context, sizeof(T), alignof(T));
    return memory ? new (memory) T(static_cast<Args&&>(args)...) : nullptr;
}
// hostNew<T>() for the create call `what`: on failure "<what>: out of host memory" to the message
// callback (the caller returns OutOfHostMemory) and nullptr.
template <class T>
T* hostNewReported(const Context* context, const char* what) noexcept {
    T* object = hostNew<T>(context);
    if (!object) context->message(MessageSeverity::Error, "%s: out of host memory", what);
    return object;
}
template <class T>
void hostDelete(const Context* context, T* object) noexcept {
    if (!object) return;
    object->~T();
    hostFree(context, object);
}

// Maps a failed VkResult to a Result and reports `what` failed through the message callback.
Result vulkanFailure(const Context* context, VkResult result, const char* what) noexcept;

// ---- owned resources ----
struct Buffer {
    VkBuffer buffer = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    VkDeviceSize size = 0;
    void* mapped = nullptr;   // host-visible buffers stay mapped
};
struct Image {
    VkImage image = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    VkImageView view = VK_NULL_HANDLE;          // view of all layers (2D or 2D array)
    VkFormat format = VK_FORMAT_UNDEFINED;
    VkExtent2D extent{};
    uint32_t layers = 1;
    VkImageLayout layout = VK_IMAGE_LAYOUT_UNDEFINED;  // tracked by the pass that owns it
};

enum class MemoryKind { DeviceLocal, HostUpload, HostReadback };

// Size a buffer / image would take, without creating it (for query*Memory).
VkDeviceSize bufferMemorySize(const Context* context, VkDeviceSize size, VkBufferUsageFlags usage) noexcept;
VkDeviceSize imageMemorySize(const Context* context, VkFormat format, VkExtent2D extent, uint32_t layers,
                             VkImageUsageFlags usage) noexcept;
void addMemoryEntry(MemoryReport* report, const char* name, VkDeviceSize bytes, bool hostVisible) noexcept;

Result createBuffer(const Context* context, VkDeviceSize size, VkBufferUsageFlags usage, MemoryKind kind,
                    const char* name, Buffer* out) noexcept;
void destroyBuffer(const Context* context, Buffer* buffer) noexcept;
Result createImage(const Context* context, VkFormat format, VkExtent2D extent, uint32_t layers,
                   VkImageUsageFlags usage, VkImageAspectFlags aspect, const char* name, Image* out) noexcept;
void destroyImage(const Context* context, Image* image) noexcept;

// One image barrier through synchronization2 (whole image, all layers).
void imageBarrier(const Context* context, VkCommandBuffer cmd, VkImage image, VkImageAspectFlags aspect,
                  VkImageLayout oldLayout, VkImageLayout newLayout, VkPipelineStageFlags2 srcStage,
                  VkAccessFlags2 srcAccess, VkPipelineStageFlags2 dstStage, VkAccessFlags2 dstAccess) noexcept;
void memoryBarrier(const Context* context, VkCommandBuffer cmd, VkPipelineStageFlags2 srcStage,
                   VkAccessFlags2 srcAccess, VkPipelineStageFlags2 dstStage, VkAccessFlags2 dstAccess) noexcept;

Result createShaderModule(const Context* context, std::span<const uint32_t> spirv, const char* name,
                          VkShaderModule* out) noexcept;

// One descriptor set holding `bindings` (descriptorCount each), from a pool of its own. On failure the
// handles already made stay in *outLayout / *outPool for the owner's destroy path; `name` prefixes
// the message ("<name> descriptor set layout" ...).
Result createDescriptorSet(const Context* context, std::span<const VkDescriptorSetLayoutBinding> bindings, const char* name,
                           VkDescriptorSetLayout* outLayout, VkDescriptorPool* outPool, VkDescriptorSet* outSet) noexcept;

// One descriptor set layout + one push-constant range starting at 0.
Result createPipelineLayout(const Context* context, VkDescriptorSetLayout setLayout, VkShaderStageFlags pushStages,
                            uint32_t pushBytes, const char* name, VkPipelineLayout* out) noexcept;

// The vertex input description of canopy_layouts.h's PackedVertex at `location` (kAttr*): binding 0,
// the format and offset the layout defines.
VkVertexInputAttributeDescription packedVertexAttribute(uint32_t location) noexcept;

// What Canopy's raster pipelines (bake ID views, light pass, the light map's initialising draw)
// differ in. Shared by all: vertex + fragment stage, binding 0 with the kVertexStride layout of
// canopy_layouts.h, triangle lists, no culling (both sides of a leaf count), one sample, dynamic
// viewport and scissor, dynamic rendering with one colour attachment.
struct RasterPipelineDesc {
    const char* name = "";                    // for messages
    VkPipelineLayout layout = VK_NULL_HANDLE;
    VkShaderModule vertexShader = VK_NULL_HANDLE, fragmentShader = VK_NULL_HANDLE;
    const VkSpecializationInfo* specialization = nullptr;   // both stages
    std::span<const VkVertexInputAttributeDescription> attributes;
    // Empty: binding 0, the packed vertex (kVertexStride). Otherwise these bindings (the light pass:
    // one per attribute plus the instance rows), with their strides dynamic when dynamicVertexStride.
    std::span<const VkVertexInputBindingDescription> bindings;
    bool dynamicVertexStride = false;
    VkFormat colorFormat = VK_FORMAT_UNDEFINED;
    VkPipelineColorBlendAttachmentState blend{};
    VkFormat depthFormat = VK_FORMAT_UNDEFINED;             // set: depth test LESS with writes
    VkFormat stencilFormat = VK_FORMAT_UNDEFINED;           // the stencil attachment's format (no depth test)
    bool stencilIncrement = false;                          // stencil op INCREMENT_AND_CLAMP on every fragment
};
Result createRasterPipeline(const Context* context, const RasterPipelineDesc& desc, VkPipeline* out) noexcept;

// The checks of a HostGeometryDesc by its description (foliage_mesh.cpp): for a foliage mesh
// (bake = false: opacity and the wind streams read, leafId not) or a bake (leafId and leafCount
// required). Messages start with `owner`.
Result checkHostGeometry(const Context* context, const HostGeometryDesc& g, const char* owner, bool bake) noexcept;

// Device-side copy of a GeometryDesc in Canopy's interleaved vertex layout (canopy_layouts.h),
// plus the alpha-mask array. Built at create time into staging; recordUpload copies once.
struct GeometryBuffers {
    Buffer vertices, indices, staging;
    Image masks;          // R8_UNORM 2D array (1x1 opaque layer when the set has no masks)
    VkSampler maskSampler = VK_NULL_HANDLE;
    uint32_t indexCount = 0;
    uint32_t vertexCount = 0;
    bool hasMasks = false;
    // GeometryDesc::wind given: vertexCount WindVertex records follow the packed vertices in
    // `vertices`, from byte windOffset; windReach is the largest wind::displacementBound at strength
    // 1 over the vertices kept.
    bool hasWind = false;
    VkDeviceSize windOffset = 0;
    float windReach = 0.f;
    bool uploaded = false;
    VkDeviceSize maskStagingOffset = 0;
    float boundsMin[3]{}, boundsMax[3]{};   // of the vertices that were kept
};
// Validates `geometry` (counts, ids, finite positions) and writes staging. `foliageOnly` drops
// triangles whose vertices are not leaves (the light pass draws foliage only).
Result createGeometryBuffers(const Context* context, const GeometryDesc& geometry, const AlphaMaskDesc& masks,
                             bool foliageOnly, const char* owner, GeometryBuffers* out) noexcept;
// Memory the same call would allocate, added to `report` under "<owner>.vertices" etc. (owner is
// "bake" or "foliage_mesh").
Result queryGeometryMemory(const Context* context, const GeometryDesc& geometry, const AlphaMaskDesc& masks,
                           bool foliageOnly, const char* owner, MemoryReport* report) noexcept;
// Only the alpha-mask array (and its staging): meshes whose geometry lives in host buffers.
Result createMaskBuffers(const Context* context, const AlphaMaskDesc& masks, const char* owner, GeometryBuffers* out) noexcept;
Result queryMaskMemory(const Context* context, const AlphaMaskDesc& masks, const char* owner, MemoryReport* report) noexcept;
// First call: copies staging into the device buffers and the mask image, with the barriers that
// make them visible to vertex input and fragment sampling. Later calls record nothing.
void recordGeometryUpload(const Context* context, VkCommandBuffer cmd, GeometryBuffers* buffers) noexcept;
void destroyGeometryBuffers(const Context* context, GeometryBuffers* buffers) noexcept;

}  // namespace canopy
