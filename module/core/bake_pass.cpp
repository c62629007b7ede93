// The bake (paper sect. 3.1): every leaf side is drawn with a unique ID into the six orthographic
// views of the bounding cube of the bake set (depth-tested against the other leaves and the
// occluders), then a compute pass counts the visible pixels of each ID. The counts are V_i, V'_i
// of Eq. 3 (canopy/ambient.h turns them into the ambient term on the CPU).
//
// Geometry: CPU arrays are packed into Canopy's vertex (one interleaved binding) and uploaded by the
// first record; host buffers (BakeDesc::source = HostBuffers) are bound in place at every record,
// one binding per attribute (position, texcoord, leaf id, mask layer) with the host's strides and
// formats, absent texcoord / mask layer read from a small constant buffer with stride 0. The six
// views then frame the host's bounds, fixed for the bake's life, so re-baking a moving pose every
// frame (the wind's per-frame re-bake, docs/wind.md) needs no re-creation and no copy.
#include <canopy/bake.h>
#include <canopy/canopy.h>
#include <canopy/diagnostics.h>
#include <canopy/canopy_layouts.h>

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <new>
#include <vector>

#include "bake_count_comp.h"
#include "bake_pass_frag.h"
#include "bake_pass_vert.h"
#include "context_internal.h"

namespace canopy {

namespace {

// Count pass shape (specialisation constants of bake_count.comp): a kCountWorkgroup^2 workgroup,
// each invocation walking kCountRunLength texels down one column (neighbouring invocations take
// neighbouring columns). See docs/bake.md for the measurements.
constexpr uint32_t kCountWorkgroup = 16;
constexpr uint32_t kCountRunLength = 32;
static_assert(kCountRunLength >= 1 && kCountRunLength <= 32, "bake_count.comp keeps one bit per texel of a segment in a uint");

// Timestamp slots.
enum Query : uint32_t {
    kQueryRasterBegin = 0,
    kQueryRasterEnd,
    kQueryCountBegin,
    kQueryCountEnd,
    kQueryCopyBegin,
    kQueryCopyEnd,
    kQueryBakeDone,   // after the counts reached the readback buffer: "results are ready"
    kQueryCount
};

constexpr VkImageUsageFlags kIdUsage =
    VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_STORAGE_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
constexpr VkImageUsageFlags kDepthUsage = VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT;
constexpr VkBufferUsageFlags kCountUsage =
    VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
constexpr VkBufferUsageFlags kReadbackUsage = VK_BUFFER_USAGE_TRANSFER_DST_BIT;

// The six views (see BakeFraming in canopy.h): `axis` points from the cube centre towards the
// viewer, rays travel along -axis; right x up = axis (right-handed camera).
struct FaceBasis {
    glm::vec3 axis, right, up;
};
constexpr FaceBasis kFaces[6] = {
    {{+1, 0, 0}, {0, 0, -1}, {0, 1, 0}},   // +X
    {{-1, 0, 0}, {0, 0, +1}, {0, 1, 0}},   // -X
    {{0, +1, 0}, {1, 0, 0}, {0, 0, -1}},   // +Y
    {{0, -1, 0}, {1, 0, 0}, {0, 0, +1}},   // -Y
    {{0, 0, +1}, {1, 0, 0}, {0, 1, 0}},    // +Z
    {{0, 0, -1}, {-1, 0, 0}, {0, 1, 0}},   // -Z
};

}  // namespace

struct Bake {
    Context* context = nullptr;
    GeometrySource source = GeometrySource::CpuArrays;
    GeometryBuffers geometry;              // CpuArrays: packed geometry + masks; HostBuffers: masks only
    HostGeometryDesc host{};               // HostBuffers: the host's streams
    Buffer hostDefaults;                   // HostBuffers: texcoord (0, 0) at 0, mask layer kMaskNone at 8
    Image idCube;                          // R32_UINT, 6 layers; array view for the count pass
    VkImageView faceViews[6]{};            // one single-layer view per face (colour attachments)
    Image depth;                           // D32_SFLOAT, one layer reused (and cleared) per face
    Buffer counts, readback;               // (2 * leafCount + 2) uints, index = id
    Buffer idReadback, idCopy;             // lazily made by recordBakeIdReadback / recordBakeIdCopy
    VkDescriptorSetLayout setLayout = VK_NULL_HANDLE;
    VkDescriptorPool descriptorPool = VK_NULL_HANDLE;
    VkDescriptorSet descriptorSet = VK_NULL_HANDLE;
    VkPipelineLayout rasterLayout = VK_NULL_HANDLE, countLayout = VK_NULL_HANDLE;
    VkPipeline rasterPipeline = VK_NULL_HANDLE, countPipeline = VK_NULL_HANDLE;
    VkQueryPool queries = VK_NULL_HANDLE;
    BakeFraming framing{};
    glm::mat4 viewProj[6]{};
    uint32_t leafCount = 0;
    uint32_t faceSize = 0;
    uint32_t countWorkgroup = kCountWorkgroup, countRunLength = kCountRunLength;
    float maskCutoff = 0.5f;
    bool recorded = false, copyRecorded = false, idReadbackRecorded = false;
};

namespace {

Result validateDesc(const Context* context, const BakeDesc& desc, uint32_t* outFaceSize) {
    if (desc.source != GeometrySource::CpuArrays && desc.source != GeometrySource::HostBuffers) {
        context->message(MessageSeverity::Error, "BakeDesc.source %u is not a GeometrySource value", uint32_t(desc.source));
        return Result::InvalidArgument;
    }
    if (desc.source == GeometrySource::HostBuffers) {
        const Result r = checkHostGeometry(context, desc.buffers, "BakeDesc", /*bake*/ true);
        if (r != Result::Success) return r;
    }
    if (desc.resolution < kMinBakeResolution || desc.resolution > kMaxBakeResolution) {
        context->message(MessageSeverity::Error, "BakeDesc.resolution %u is outside %u..%u", desc.resolution, kMinBakeResolution,
                         kMaxBakeResolution);
        return Result::InvalidArgument;
    }
    if (desc.supersample < 1) {
        context->message(MessageSeverity::Error, "BakeDesc.supersample %u must be >= 1", desc.supersample);
        return Result::InvalidArgument;
    }
    const VkPhysicalDeviceLimits& limits = context->properties.limits;
    const uint64_t limit = std::min<uint64_t>({kMaxBakeFaceSize, limits.maxImageDimension2D, limits.maxFramebufferWidth,
                                               limits.maxFramebufferHeight, limits.maxViewportDimensions[0],
                                               limits.maxViewportDimensions[1]});
    const uint64_t faceSize = uint64_t(desc.resolution) * desc.supersample;
    if (faceSize > limit) {
        context->message(MessageSeverity::Error,
                         "BakeDesc.supersample %u: resolution * supersample = %llu exceeds the face size limit %llu "
                         "(kMaxBakeFaceSize %u or the device's image/framebuffer limit)",
                         desc.supersample, static_cast<unsigned long long>(faceSize), static_cast<unsigned long long>(limit),
                         kMaxBakeFaceSize);
        return Result::InvalidArgument;
    }
    if (desc.masks.alpha && !(desc.masks.cutoff >= 0.f && desc.masks.cutoff <= 1.f)) {
        context->message(MessageSeverity::Error, "BakeDesc.masks.cutoff %g is outside [0, 1]", double(desc.masks.cutoff));
        return Result::InvalidArgument;
    }
    // The count of one id over six faces must fit a uint (6 * 8192^2 < 2^32) -- holds by the limit above.
    *outFaceSize = uint32_t(faceSize);
    return Result::Success;
}

VkDeviceSize countBytes(uint32_t leafCount) { return (VkDeviceSize(leafCount) * 2 + 2) * sizeof(uint32_t); }

constexpr VkDeviceSize kHostDefaultsBytes = 16;

// The vertex input of the raster pipeline: the packed vertex (CpuArrays) or one binding per host
// stream. `bindings` and `attributes` hold 4 entries; returns the binding count (0 = packed).
uint32_t rasterVertexInput(const Bake* bake, VkVertexInputBindingDescription* bindings, VkVertexInputAttributeDescription* attributes) {
    const uint32_t locations[4] = {layout::kAttrPosition, layout::kAttrTexcoord, layout::kAttrLeafId, layout::kAttrMaskLayer};
    if (bake->source == GeometrySource::CpuArrays) {
        for (int a = 0; a < 4; ++a) attributes[a] = packedVertexAttribute(locations[a]);
        return 0;
    }
    const HostVertexAttribute* streams[4] = {&bake->host.position, &bake->host.texcoord, &bake->host.leafId, &bake->host.maskLayer};
    const VkFormat absent[4] = {VK_FORMAT_UNDEFINED, VK_FORMAT_R32G32_SFLOAT, VK_FORMAT_UNDEFINED, VK_FORMAT_R32_UINT};
    for (uint32_t b = 0; b < 4; ++b) {
        const bool present = streams[b]->buffer != VK_NULL_HANDLE;
        bindings[b] = {b, present ? streams[b]->stride : 0u, VK_VERTEX_INPUT_RATE_VERTEX};
        attributes[b] = {locations[b], b, present ? streams[b]->format : absent[b], 0};
    }
    return 4;
}

void bindGeometry(const Bake* bake, VkCommandBuffer cmd) {
    const auto& vk = bake->context->vk;
    if (bake->source == GeometrySource::CpuArrays) {
        const VkDeviceSize zero = 0;
        vk.vkCmdBindVertexBuffers(cmd, 0, 1, &bake->geometry.vertices.buffer, &zero);
        vk.vkCmdBindIndexBuffer(cmd, bake->geometry.indices.buffer, 0, VK_INDEX_TYPE_UINT32);
        return;
    }
    const HostVertexAttribute* streams[4] = {&bake->host.position, &bake->host.texcoord, &bake->host.leafId, &bake->host.maskLayer};
    const VkDeviceSize fallback[4] = {0, 0, 0, 8};
    VkBuffer buffers[4];
    VkDeviceSize offsets[4];
    for (int b = 0; b < 4; ++b) {
        const bool present = streams[b]->buffer != VK_NULL_HANDLE;
        buffers[b] = present ? streams[b]->buffer : bake->hostDefaults.buffer;
        offsets[b] = present ? streams[b]->offset : fallback[b];
    }
    vk.vkCmdBindVertexBuffers(cmd, 0, 4, buffers, offsets);
    vk.vkCmdBindIndexBuffer(cmd, bake->host.indexBuffer, bake->host.indexOffset, bake->host.indexType);
}

void computeFraming(Bake* bake) {
    const GeometryBuffers& g = bake->geometry;
    glm::vec3 lo(g.boundsMin[0], g.boundsMin[1], g.boundsMin[2]);
    glm::vec3 hi(g.boundsMax[0], g.boundsMax[1], g.boundsMax[2]);
    const glm::vec3 center = 0.5f * (lo + hi);
    const glm::vec3 halfSide = 0.5f * (hi - lo);
    const float half = std::max({halfSide.x, halfSide.y, halfSide.z});
    // The margin keeps geometry lying on the cube boundary strictly inside the views and the depth
    // range. Its absolute part follows the float spacing of the coordinates (the larger of the set's
    // size and its distance from the origin), so a millimetre-sized set keeps its resolution.
    const float scale = std::max({half, std::abs(center.x), std::abs(center.y), std::abs(center.z)});
    float h = half * (1.f + 1e-3f) + 1e-5f * scale;
    if (!(h > 0.f)) h = 1e-6f;  // a set collapsed to the origin: any non-zero cube frames it
    BakeFraming& f = bake->framing;
    f.center[0] = center.x;
    f.center[1] = center.y;
    f.center[2] = center.z;
    f.halfExtent = h;
    f.faceSize = bake->faceSize;
    const float texel = 2.f * h / float(bake->faceSize);
    f.texelArea = texel * texel;
    for (int face = 0; face < 6; ++face) {
        const FaceBasis& b = kFaces[face];
        // x_ndc = right.(p-c)/h; y_ndc = -up.(p-c)/h (Vulkan's framebuffer y points down, row 0 = +up);
        // z = 1/2 - axis.(p-c)/(2h): 0 nearest the viewer, 1 farthest; LESS keeps the nearest.
        // The y flip keeps the viewer's counter-clockwise counter-clockwise in Vulkan's sense.
        glm::mat4 m(0.f);
        const glm::vec3 rows[3] = {b.right / h, -b.up / h, -b.axis / (2.f * h)};
        const float offsets[3] = {0.f, 0.f, 0.5f};
        for (int r = 0; r < 3; ++r) {
            m[0][r] = rows[r].x;
            m[1][r] = rows[r].y;
            m[2][r] = rows[r].z;
            m[3][r] = offsets[r] - glm::dot(rows[r], center);
        }
        m[3][3] = 1.f;
        bake->viewProj[face] = m;
    }
}

Result createDescriptors(Bake* bake) {
    Context* c = bake->context;
    VkDescriptorSetLayoutBinding bindings[3]{};
    bindings[0] = {layout::kBindingAlphaMasks, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT, nullptr};
    bindings[1] = {layout::kBindingIdCube, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
    bindings[2] = {layout::kBindingCounts, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
    const Result r = createDescriptorSet(c, bindings, "bake", &bake->setLayout, &bake->descriptorPool, &bake->descriptorSet);
    if (r != Result::Success) return r;

    const VkDescriptorImageInfo maskInfo{bake->geometry.maskSampler, bake->geometry.masks.view,
                                         VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
    const VkDescriptorImageInfo idInfo{VK_NULL_HANDLE, bake->idCube.view, VK_IMAGE_LAYOUT_GENERAL};
    const VkDescriptorBufferInfo countInfo{bake->counts.buffer, 0, VK_WHOLE_SIZE};
    VkWriteDescriptorSet writes[3]{};
    for (uint32_t i = 0; i < 3; ++i) {
        writes[i].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
        writes[i].dstSet = bake->descriptorSet;
        writes[i].dstBinding = bindings[i].binding;
        writes[i].descriptorCount = 1;
        writes[i].descriptorType = bindings[i].descriptorType;
    }
    writes[0].pImageInfo = &maskInfo;
    writes[1].pImageInfo = &idInfo;
    writes[2].pBufferInfo = &countInfo;
    c->vk.vkUpdateDescriptorSets(c->device(), 3, writes, 0, nullptr);
    return Result::Success;
}

Result createRasterPipeline(Bake* bake) {
    Context* c = bake->context;
    Result r = createPipelineLayout(c, bake->setLayout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT,
                                    sizeof(layout::BakeRasterPush), "bake raster pipeline layout", &bake->rasterLayout);
    if (r != Result::Success) return r;
    VkShaderModule vert = VK_NULL_HANDLE, frag = VK_NULL_HANDLE;
    r = createShaderModule(c, bake_pass_vert, "bake_pass.vert", &vert);
    if (r == Result::Success) r = createShaderModule(c, bake_pass_frag, "bake_pass.frag", &frag);
    if (r == Result::Success) {
        const VkBool32 useMask = bake->geometry.hasMasks ? VK_TRUE : VK_FALSE;
        const VkSpecializationMapEntry entry{layout::kSpecUseAlphaMask, 0, sizeof(VkBool32)};
        const VkSpecializationInfo spec{1, &entry, sizeof useMask, &useMask};
        VkVertexInputBindingDescription bindings[4];
        VkVertexInputAttributeDescription attributes[4];
        const uint32_t bindingCount = rasterVertexInput(bake, bindings, attributes);
        RasterPipelineDesc desc;
        desc.bindings = std::span(bindings, bindingCount);
        desc.name = "vkCreateGraphicsPipelines (bake raster)";
        desc.layout = bake->rasterLayout;
        desc.vertexShader = vert;
        desc.fragmentShader = frag;
        desc.specialization = &spec;
        desc.attributes = attributes;
        desc.colorFormat = VK_FORMAT_R32_UINT;  // integer target: no MSAA, supersample instead
        desc.blend.colorWriteMask = VK_COLOR_COMPONENT_R_BIT;
        desc.depthFormat = VK_FORMAT_D32_SFLOAT;  // the nearest leaf wins each pixel
        r = createRasterPipeline(c, desc, &bake->rasterPipeline);
    }
    if (vert) c->vk.vkDestroyShaderModule(c->device(), vert, c->allocator());
    if (frag) c->vk.vkDestroyShaderModule(c->device(), frag, c->allocator());
    return r;
}

Result createCountPipeline(Bake* bake) {
    Context* c = bake->context;
    Result r = createPipelineLayout(c, bake->setLayout, VK_SHADER_STAGE_COMPUTE_BIT, sizeof(layout::BakeCountPush),
                                    "bake count pipeline layout", &bake->countLayout);
    if (r != Result::Success) return r;
    VkShaderModule comp = VK_NULL_HANDLE;
    r = createShaderModule(c, bake_count_comp, "bake_count.comp", &comp);
    if (r != Result::Success) return r;
    // The workgroup size and run length are specialisation constants (LocalSizeId; the context
    // requires maintenance4); the dispatch in recordBake is sized from the same values.
    const uint32_t specValues[2] = {bake->countWorkgroup, bake->countRunLength};
    const VkSpecializationMapEntry specEntries[2] = {{layout::kSpecCountWorkgroup, 0, sizeof(uint32_t)},
                                                     {layout::kSpecCountRunLength, sizeof(uint32_t), sizeof(uint32_t)}};
    const VkSpecializationInfo spec{2, specEntries, sizeof specValues, specValues};
    VkComputePipelineCreateInfo info{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
    info.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO, nullptr, 0, VK_SHADER_STAGE_COMPUTE_BIT, comp, "main", &spec};
    info.layout = bake->countLayout;
    const VkResult vr =
        c->vk.vkCreateComputePipelines(c->device(), c->desc.pipelineCache, 1, &info, c->allocator(), &bake->countPipeline);
    if (vr != VK_SUCCESS) {
        bake->countPipeline = VK_NULL_HANDLE;
        r = vulkanFailure(c, vr, "vkCreateComputePipelines (bake count)");
    }
    c->vk.vkDestroyShaderModule(c->device(), comp, c->allocator());
    return r;
}

Result createFaceViews(Bake* bake) {
    Context* c = bake->context;
    for (uint32_t face = 0; face < 6; ++face) {
        VkImageViewCreateInfo view{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
        view.image = bake->idCube.image;
        view.viewType = VK_IMAGE_VIEW_TYPE_2D;
        view.format = VK_FORMAT_R32_UINT;
        view.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, face, 1};
        const VkResult vr = c->vk.vkCreateImageView(c->device(), &view, c->allocator(), &bake->faceViews[face]);
        if (vr != VK_SUCCESS) {
            bake->faceViews[face] = VK_NULL_HANDLE;
            return vulkanFailure(c, vr, "bake ID face view");
        }
    }
    return Result::Success;
}

void writeTimestamp(const Bake* bake, VkCommandBuffer cmd, uint32_t query) {
    // ALL_COMMANDS: the stamp is written once every earlier command has finished.
    if (bake->context->timestampValidBits) bake->context->vk.vkCmdWriteTimestamp2(cmd, VK_PIPELINE_STAGE_2_ALL_COMMANDS_BIT, bake->queries, query);
}

void resetQueries(const Bake* bake, VkCommandBuffer cmd, uint32_t first, uint32_t count) {
    if (bake->context->timestampValidBits) bake->context->vk.vkCmdResetQueryPool(cmd, bake->queries, first, count);
}

// Reads `count` consecutive timestamps; false when any is not yet available.
bool readTimestamps(const Bake* bake, uint32_t first, uint32_t count, uint64_t* out) {
    const Context* c = bake->context;
    uint64_t values[2 * kQueryCount]{};
    const VkResult vr = c->vk.vkGetQueryPoolResults(c->device(), bake->queries, first, count, sizeof(uint64_t) * 2 * count, values,
                                                    sizeof(uint64_t) * 2, VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WITH_AVAILABILITY_BIT);
    if (vr != VK_SUCCESS && vr != VK_NOT_READY) return false;
    const uint64_t mask = c->timestampValidBits >= 64 ? ~0ull : ((1ull << c->timestampValidBits) - 1);
    for (uint32_t i = 0; i < count; ++i) {
        if (values[2 * i + 1] == 0) return false;
        out[i] = values[2 * i] & mask;
    }
    return true;
}

double ticksToNs(const Context* c, uint64_t begin, uint64_t end) {
    return end >= begin ? double(end - begin) * double(c->timestampPeriodNs) : 0.0;
}

Result ensureBuffer(Bake* bake, Buffer* buffer, VkDeviceSize bytes, VkBufferUsageFlags usage, MemoryKind kind, const char* name) {
    if (buffer->buffer) return Result::Success;
    return createBuffer(bake->context, bytes, usage, kind, name, buffer);
}

// CpuArrays: packed and staged. HostBuffers: the masks, the constant stream, the host's bounds.
Result createBakeGeometry(Bake* bake, const BakeDesc& desc) {
    Context* context = bake->context;
    if (desc.source == GeometrySource::CpuArrays) {
        bake->leafCount = desc.geometry.leafCount;
        return createGeometryBuffers(context, desc.geometry, desc.masks, /*foliageOnly*/ false, "bake", &bake->geometry);
    }
    bake->host = desc.buffers;
    bake->leafCount = desc.buffers.leafCount;
    Result r = createMaskBuffers(context, desc.masks, "bake", &bake->geometry);
    if (r == Result::Success)
        r = createBuffer(context, kHostDefaultsBytes, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT, MemoryKind::HostUpload, "bake.vertex_defaults",
                         &bake->hostDefaults);
    if (r != Result::Success) return r;
    const uint32_t values[4] = {0u, 0u, layout::kMaskNone, 0u};  // texcoord (0.0, 0.0) as bits, no mask
    std::memcpy(bake->hostDefaults.mapped, values, sizeof values);
    std::memcpy(bake->geometry.boundsMin, desc.buffers.boundsMin, sizeof bake->geometry.boundsMin);
    std::memcpy(bake->geometry.boundsMax, desc.buffers.boundsMax, sizeof bake->geometry.boundsMax);
    bake->geometry.indexCount = desc.buffers.indexCount;
    return Result::Success;
}

}  // namespace

Result queryBakeMemory(Context* context, const BakeDesc& desc, MemoryReport* outReport) noexcept {
    if (!context || !outReport) return Result::InvalidArgument;
    *outReport = {};
    uint32_t faceSize = 0;
    Result r = validateDesc(context, desc, &faceSize);
    if (r != Result::Success) return r;
    const bool host = desc.source == GeometrySource::HostBuffers;
    r = host ? queryMaskMemory(context, desc.masks, "bake", outReport)
             : queryGeometryMemory(context, desc.geometry, desc.masks, /*foliageOnly*/ false, "bake", outReport);
    if (r != Result::Success) return r;
    if (host)
        addMemoryEntry(outReport, "bake.vertex_defaults", bufferMemorySize(context, kHostDefaultsBytes, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT),
                       true);
    const uint32_t leafCount = host ? desc.buffers.leafCount : desc.geometry.leafCount;
    const VkExtent2D extent{faceSize, faceSize};
    addMemoryEntry(outReport, "bake.id_cube", imageMemorySize(context, VK_FORMAT_R32_UINT, extent, 6, kIdUsage), false);
    addMemoryEntry(outReport, "bake.depth", imageMemorySize(context, VK_FORMAT_D32_SFLOAT, extent, 1, kDepthUsage), false);
    addMemoryEntry(outReport, "bake.counts", bufferMemorySize(context, countBytes(leafCount), kCountUsage), false);
    addMemoryEntry(outReport, "bake.readback", bufferMemorySize(context, countBytes(leafCount), kReadbackUsage), true);
    return Result::Success;
}

Result createBake(Context* context, const BakeDesc& desc, Bake** outBake) noexcept {
    if (!outBake) return Result::InvalidArgument;
    *outBake = nullptr;
    if (!context) return Result::InvalidArgument;
    uint32_t faceSize = 0;
    Result r = validateDesc(context, desc, &faceSize);
    if (r != Result::Success) return r;
    Bake* bake = hostNew<Bake>(context);
    if (!bake) {
        context->message(MessageSeverity::Error, "out of host memory creating the bake");
        return Result::OutOfHostMemory;
    }
    bake->context = context;
    bake->source = desc.source;
    bake->faceSize = faceSize;
    bake->maskCutoff = desc.masks.cutoff;
    r = createBakeGeometry(bake, desc);
    const VkExtent2D extent{faceSize, faceSize};
    if (r == Result::Success)
        r = createImage(context, VK_FORMAT_R32_UINT, extent, 6, kIdUsage, VK_IMAGE_ASPECT_COLOR_BIT, "bake ID cube", &bake->idCube);
    if (r == Result::Success)
        r = createImage(context, VK_FORMAT_D32_SFLOAT, extent, 1, kDepthUsage, VK_IMAGE_ASPECT_DEPTH_BIT, "bake depth", &bake->depth);
    if (r == Result::Success)
        r = createBuffer(context, countBytes(bake->leafCount), kCountUsage, MemoryKind::DeviceLocal, "bake counts", &bake->counts);
    if (r == Result::Success)
        r = createBuffer(context, countBytes(bake->leafCount), kReadbackUsage, MemoryKind::HostReadback, "bake readback",
                         &bake->readback);
    if (r == Result::Success) r = createFaceViews(bake);
    if (r == Result::Success) r = createDescriptors(bake);
    if (r == Result::Success) r = createRasterPipeline(bake);
    if (r == Result::Success) {
        try {
            r = createCountPipeline(bake);
        } catch (const std::bad_alloc&) {
            r = Result::OutOfHostMemory;
        }
    }
    if (r == Result::Success && context->timestampValidBits) {
        VkQueryPoolCreateInfo info{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
        info.queryType = VK_QUERY_TYPE_TIMESTAMP;
        info.queryCount = kQueryCount;
        const VkResult vr = context->vk.vkCreateQueryPool(context->device(), &info, context->allocator(), &bake->queries);
        if (vr != VK_SUCCESS) {
            bake->queries = VK_NULL_HANDLE;
            r = vulkanFailure(context, vr, "bake timestamp query pool");
        }
    }
    if (r != Result::Success) {
        destroyBake(bake);
        return r;
    }
    computeFraming(bake);
    *outBake = bake;
    return Result::Success;
}

Result recordBake(Bake* bake, VkCommandBuffer cmd) noexcept {
    if (!bake || !cmd) return Result::InvalidArgument;
    const Context* c = bake->context;
    const auto& vk = c->vk;
    resetQueries(bake, cmd, kQueryRasterBegin, kQueryCopyBegin - kQueryRasterBegin);
    resetQueries(bake, cmd, kQueryBakeDone, 1);
    recordGeometryUpload(c, cmd, &bake->geometry);

    // Counts: clear after the previous bake's atomics and readback copy are done with them.
    memoryBarrier(c, cmd, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_2_COPY_BIT,
                  VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT, VK_PIPELINE_STAGE_2_TRANSFER_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT);
    vk.vkCmdFillBuffer(cmd, bake->counts.buffer, 0, VK_WHOLE_SIZE, 0u);

    writeTimestamp(bake, cmd, kQueryRasterBegin);
    // The ID cube's old content is discarded; wait for earlier count passes and copies reading it.
    imageBarrier(c, cmd, bake->idCube.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                 VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_2_COPY_BIT,
                 VK_ACCESS_2_NONE, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT);

    const VkPipelineStageFlags2 depthStages = VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT;
    const VkAccessFlags2 depthAccess = VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
    layout::BakeRasterPush push{};
    push.maskCutoff = glm::vec4(bake->maskCutoff, 0.f, 0.f, 0.f);
    const VkViewport faceViewport{0.f, 0.f, float(bake->faceSize), float(bake->faceSize), 0.f, 1.f};
    const VkRect2D faceScissor{{0, 0}, {bake->faceSize, bake->faceSize}};
    for (uint32_t face = 0; face < 6; ++face) {
        // One depth image serves all faces: each face waits for the previous face's depth tests.
        imageBarrier(c, cmd, bake->depth.image, VK_IMAGE_ASPECT_DEPTH_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                     VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL, depthStages, VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
                     depthStages, depthAccess);
        VkRenderingAttachmentInfo color{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
        color.imageView = bake->faceViews[face];
        color.imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
        color.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
        color.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
        color.clearValue.color.uint32[0] = layout::kIdNoLeaf;
        VkRenderingAttachmentInfo depth{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
        depth.imageView = bake->depth.view;
        depth.imageLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
        depth.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
        depth.storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
        depth.clearValue.depthStencil.depth = 1.f;
        VkRenderingInfo rendering{VK_STRUCTURE_TYPE_RENDERING_INFO};
        rendering.renderArea = {{0, 0}, {bake->faceSize, bake->faceSize}};
        rendering.layerCount = 1;
        rendering.colorAttachmentCount = 1;
        rendering.pColorAttachments = &color;
        rendering.pDepthAttachment = &depth;
        vk.vkCmdBeginRendering(cmd, &rendering);
        vk.vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, bake->rasterPipeline);
        vk.vkCmdSetViewport(cmd, 0, 1, &faceViewport);
        vk.vkCmdSetScissor(cmd, 0, 1, &faceScissor);
        vk.vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, bake->rasterLayout, 0, 1, &bake->descriptorSet, 0, nullptr);
        bindGeometry(bake, cmd);
        push.viewProj = bake->viewProj[face];
        vk.vkCmdPushConstants(cmd, bake->rasterLayout, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof push, &push);
        vk.vkCmdDrawIndexed(cmd, bake->geometry.indexCount, 1, 0, 0, 0);
        vk.vkCmdEndRendering(cmd);
    }
    writeTimestamp(bake, cmd, kQueryRasterEnd);

    // Colour writes -> count pass (storage reads) and any later ID copy; clear -> atomics.
    imageBarrier(c, cmd, bake->idCube.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                 VK_IMAGE_LAYOUT_GENERAL, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
                 VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_2_COPY_BIT,
                 VK_ACCESS_2_SHADER_STORAGE_READ_BIT | VK_ACCESS_2_TRANSFER_READ_BIT);
    bake->idCube.layout = VK_IMAGE_LAYOUT_GENERAL;
    // TRANSFER, not CLEAR: validation layers of this era book vkCmdFillBuffer under the copy stage.
    memoryBarrier(c, cmd, VK_PIPELINE_STAGE_2_TRANSFER_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT,
                  VK_ACCESS_2_SHADER_STORAGE_READ_BIT | VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT);

    writeTimestamp(bake, cmd, kQueryCountBegin);
    vk.vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, bake->countPipeline);
    vk.vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, bake->countLayout, 0, 1, &bake->descriptorSet, 0, nullptr);
    layout::BakeCountPush countPush{};
    countPush.extent = glm::uvec4(bake->faceSize, bake->faceSize, 6u, bake->leafCount);
    vk.vkCmdPushConstants(cmd, bake->countLayout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof countPush, &countPush);
    // x: one invocation per column; y: one per segment of countRunLength rows.
    const uint32_t segmentsPerColumn = (bake->faceSize + bake->countRunLength - 1) / bake->countRunLength;
    vk.vkCmdDispatch(cmd, (bake->faceSize + bake->countWorkgroup - 1) / bake->countWorkgroup,
                     (segmentsPerColumn + bake->countWorkgroup - 1) / bake->countWorkgroup, 6);
    writeTimestamp(bake, cmd, kQueryCountEnd);

    // Atomics -> copy to the readback buffer -> host.
    memoryBarrier(c, cmd, VK_PIPELINE_STAGE_2_COMPUTE_SHADER_BIT, VK_ACCESS_2_SHADER_STORAGE_WRITE_BIT, VK_PIPELINE_STAGE_2_COPY_BIT,
                  VK_ACCESS_2_TRANSFER_READ_BIT);
    const VkBufferCopy region{0, 0, bake->counts.size};
    vk.vkCmdCopyBuffer(cmd, bake->counts.buffer, bake->readback.buffer, 1, &region);
    memoryBarrier(c, cmd, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_HOST_BIT,
                  VK_ACCESS_2_HOST_READ_BIT);
    writeTimestamp(bake, cmd, kQueryBakeDone);
    bake->recorded = true;
    return Result::Success;
}

Result readBakeCounts(const Bake* bake, uint32_t* outFrontBack, size_t count) noexcept {
    if (!bake || (!outFrontBack && count)) return Result::InvalidArgument;
    if (count > size_t(bake->leafCount) * 2) {
        bake->context->message(MessageSeverity::Error, "readBakeCounts: count %zu exceeds 2 * leafCount = %llu", count,
                               static_cast<unsigned long long>(bake->leafCount) * 2);
        return Result::InvalidArgument;
    }
    if (!bake->recorded) return Result::NotReady;
    uint64_t done = 0;
    if (bake->context->timestampValidBits && !readTimestamps(bake, kQueryBakeDone, 1, &done)) return Result::NotReady;
    // Entry 0/1 of the buffer belong to id 0/1 (no leaf); leaf l's sides are entries 2l, 2l+1.
    if (count > 0)  // memcpy with a null destination is undefined even for 0 bytes
        std::memcpy(outFrontBack, static_cast<const uint32_t*>(bake->readback.mapped) + 2, count * sizeof(uint32_t));
    return Result::Success;
}

Result readBakeTimings(const Bake* bake, double* outRasterNs, double* outCountNs) noexcept {
    if (!bake) return Result::InvalidArgument;
    if (!bake->recorded) return Result::NotReady;
    uint64_t t[4]{};
    if (bake->context->timestampValidBits && !readTimestamps(bake, kQueryRasterBegin, 4, t)) return Result::NotReady;
    if (outRasterNs) *outRasterNs = ticksToNs(bake->context, t[0], t[1]);
    if (outCountNs) *outCountNs = ticksToNs(bake->context, t[2], t[3]);
    return Result::Success;
}

BakeFraming bakeFraming(const Bake* bake) noexcept { return bake ? bake->framing : BakeFraming{}; }

Result recordBakeIdReadback(Bake* bake, VkCommandBuffer cmd, uint32_t face) noexcept {
    if (!bake || !cmd) return Result::InvalidArgument;
    if (face >= 6) {
        bake->context->message(MessageSeverity::Error, "recordBakeIdReadback: face %u is not 0..5", face);
        return Result::InvalidArgument;
    }
    if (!bake->recorded) {
        bake->context->message(MessageSeverity::Error, "recordBakeIdReadback: record the bake first");
        return Result::NotReady;
    }
    const VkDeviceSize bytes = VkDeviceSize(bake->faceSize) * bake->faceSize * sizeof(uint32_t);
    Result r = ensureBuffer(bake, &bake->idReadback, bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, MemoryKind::HostReadback,
                            "bake ID readback");
    if (r != Result::Success) return r;
    const Context* c = bake->context;
    // An earlier readback copy wrote the same buffer.
    memoryBarrier(c, cmd, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_COPY_BIT,
                  VK_ACCESS_2_TRANSFER_WRITE_BIT);
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, face, 1};
    region.imageExtent = {bake->faceSize, bake->faceSize, 1};
    c->vk.vkCmdCopyImageToBuffer(cmd, bake->idCube.image, VK_IMAGE_LAYOUT_GENERAL, bake->idReadback.buffer, 1, &region);
    memoryBarrier(c, cmd, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_HOST_BIT,
                  VK_ACCESS_2_HOST_READ_BIT);
    bake->idReadbackRecorded = true;
    return Result::Success;
}

Result readBakeIds(const Bake* bake, uint32_t* outIds, size_t count) noexcept {
    if (!bake || (!outIds && count)) return Result::InvalidArgument;
    if (!bake->idReadbackRecorded) return Result::NotReady;
    if (count > size_t(bake->faceSize) * bake->faceSize) {
        bake->context->message(MessageSeverity::Error, "readBakeIds: count %zu exceeds faceSize^2", count);
        return Result::InvalidArgument;
    }
    if (count > 0) std::memcpy(outIds, bake->idReadback.mapped, count * sizeof(uint32_t));
    return Result::Success;
}

Result recordBakeIdCopy(Bake* bake, VkCommandBuffer cmd) noexcept {
    if (!bake || !cmd) return Result::InvalidArgument;
    if (!bake->recorded) {
        bake->context->message(MessageSeverity::Error, "recordBakeIdCopy: record the bake first");
        return Result::NotReady;
    }
    const VkDeviceSize bytes = VkDeviceSize(bake->faceSize) * bake->faceSize * 6 * sizeof(uint32_t);
    Result r = ensureBuffer(bake, &bake->idCopy, bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, MemoryKind::DeviceLocal, "bake ID copy");
    if (r != Result::Success) return r;
    const Context* c = bake->context;
    resetQueries(bake, cmd, kQueryCopyBegin, 2);
    memoryBarrier(c, cmd, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_COPY_BIT,
                  VK_ACCESS_2_TRANSFER_WRITE_BIT);
    writeTimestamp(bake, cmd, kQueryCopyBegin);
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 6};
    region.imageExtent = {bake->faceSize, bake->faceSize, 1};
    c->vk.vkCmdCopyImageToBuffer(cmd, bake->idCube.image, VK_IMAGE_LAYOUT_GENERAL, bake->idCopy.buffer, 1, &region);
    writeTimestamp(bake, cmd, kQueryCopyEnd);
    bake->copyRecorded = true;
    return Result::Success;
}

Result readBakeIdCopyTiming(const Bake* bake, double* outCopyNs) noexcept {
    if (!bake) return Result::InvalidArgument;
    if (!bake->copyRecorded) return Result::NotReady;
    uint64_t t[2]{};
    if (bake->context->timestampValidBits && !readTimestamps(bake, kQueryCopyBegin, 2, t)) return Result::NotReady;
    if (outCopyNs) *outCopyNs = ticksToNs(bake->context, t[0], t[1]);
    return Result::Success;
}

Result bakeAllocatedMemory(const Bake* bake, MemoryReport* outReport) noexcept {
    if (!bake || !outReport) return Result::InvalidArgument;
    *outReport = {};
    const Context* c = bake->context;
    auto bufferBytes = [&](const Buffer& b) {
        VkMemoryRequirements req{};
        if (!b.buffer) return VkDeviceSize(0);  // host-buffer geometry: no vertex or index buffer of Canopy's
        c->vk.vkGetBufferMemoryRequirements(c->device(), b.buffer, &req);
        return req.size;
    };
    auto imageBytes = [&](const Image& i) {
        VkMemoryRequirements req{};
        c->vk.vkGetImageMemoryRequirements(c->device(), i.image, &req);
        return req.size;
    };
    const GeometryBuffers& g = bake->geometry;
    addMemoryEntry(outReport, "bake.vertices", bufferBytes(g.vertices), false);
    addMemoryEntry(outReport, "bake.indices", bufferBytes(g.indices), false);
    addMemoryEntry(outReport, "bake.alpha_masks", imageBytes(g.masks), false);
    addMemoryEntry(outReport, "bake.staging", bufferBytes(g.staging), true);
    addMemoryEntry(outReport, "bake.id_cube", imageBytes(bake->idCube), false);
    addMemoryEntry(outReport, "bake.depth", imageBytes(bake->depth), false);
    addMemoryEntry(outReport, "bake.counts", bufferBytes(bake->counts), false);
    addMemoryEntry(outReport, "bake.readback", bufferBytes(bake->readback), true);
    return Result::Success;
}

void destroyBake(Bake* bake) noexcept {
    if (!bake) return;
    Context* c = bake->context;
    const VkDevice device = c->device();
    if (bake->queries) c->vk.vkDestroyQueryPool(device, bake->queries, c->allocator());
    if (bake->countPipeline) c->vk.vkDestroyPipeline(device, bake->countPipeline, c->allocator());
    if (bake->rasterPipeline) c->vk.vkDestroyPipeline(device, bake->rasterPipeline, c->allocator());
    if (bake->countLayout) c->vk.vkDestroyPipelineLayout(device, bake->countLayout, c->allocator());
    if (bake->rasterLayout) c->vk.vkDestroyPipelineLayout(device, bake->rasterLayout, c->allocator());
    if (bake->descriptorPool) c->vk.vkDestroyDescriptorPool(device, bake->descriptorPool, c->allocator());
    if (bake->setLayout) c->vk.vkDestroyDescriptorSetLayout(device, bake->setLayout, c->allocator());
    for (VkImageView view : bake->faceViews)
        if (view) c->vk.vkDestroyImageView(device, view, c->allocator());
    destroyBuffer(c, &bake->idCopy);
    destroyBuffer(c, &bake->idReadback);
    destroyBuffer(c, &bake->readback);
    destroyBuffer(c, &bake->counts);
    destroyBuffer(c, &bake->hostDefaults);
    destroyImage(c, &bake->depth);
    destroyImage(c, &bake->idCube);
    destroyGeometryBuffers(c, &bake->geometry);
    hostDelete(c, bake);
}

}  // namespace canopy
