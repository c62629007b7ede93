// Geometry handed to a pass: validated, interleaved into canopy_layouts.h's vertex layout, staged,
// and copied to device memory by the first record call of the pass that owns it.
#include <canopy/canopy_layouts.h>
#include <canopy/wind.h>

#include <cmath>
#include <cstring>
#include <new>
#include <vector>

#include "context_internal.h"

namespace canopy {

namespace {

using layout::PackedVertex;

struct Plan {
    std::vector<uint32_t> keptIndices;  // triangles that pass the filter, original vertex numbering
    VkDeviceSize vertexBytes = 0, indexBytes = 0, maskBytes = 0;
    VkExtent2D maskExtent{1, 1};
    uint32_t maskLayers = 1;
    bool hasMasks = false;
};

// The alpha-mask array (a 1x1 opaque layer without masks, so the descriptor set is always complete).
Result planMasks(const Context* context, const AlphaMaskDesc& masks, const char* owner, Plan* plan) {
    plan->hasMasks = masks.alpha && masks.layers > 0 && masks.width > 0 && masks.height > 0;
    if (plan->hasMasks) {
        if (masks.width > 4096 || masks.height > 4096 || masks.layers > 256) {
            context->message(MessageSeverity::Error, "%s: alpha masks %ux%ux%u exceed 4096x4096x256", owner, masks.width,
                             masks.height, masks.layers);
            return Result::InvalidArgument;
        }
        plan->maskExtent = {masks.width, masks.height};
        plan->maskLayers = masks.layers;
    }
    plan->maskBytes = VkDeviceSize(plan->maskExtent.width) * plan->maskExtent.height * plan->maskLayers;
    return Result::Success;
}

Result validateAndPlan(const Context* context, const GeometryDesc& g, const AlphaMaskDesc& masks, bool foliageOnly,
                       const char* owner, Plan* plan) {
    if (!g.positions || !g.indices || g.vertexCount == 0 || g.indexCount == 0) {
        context->message(MessageSeverity::Error, "%s: geometry has no vertices or no indices", owner);
        return Result::InvalidArgument;
    }
    if (g.indexCount % 3 != 0) {
        context->message(MessageSeverity::Error, "%s: indexCount %u is not a multiple of 3", owner, g.indexCount);
        return Result::InvalidArgument;
    }
    if (g.leafCount > 0 && !g.leafIds) {
        context->message(MessageSeverity::Error, "%s: leafCount is %u but leafIds is null", owner, g.leafCount);
        return Result::InvalidArgument;
    }
    if (g.leafCount >= (1u << 31)) {
        context->message(MessageSeverity::Error, "%s: leafCount %u exceeds the ID encoding (2^31 - 1)", owner, g.leafCount);
        return Result::InvalidArgument;
    }
    for (uint32_t v = 0; v < g.vertexCount; ++v) {
        for (int k = 0; k < 3; ++k) {
            if (!std::isfinite(g.positions[3 * v + k])) {
                context->message(MessageSeverity::Error, "%s: vertex %u has a non-finite position", owner, v);
                return Result::InvalidArgument;
            }
        }
        if (g.leafIds && g.leafIds[v] > g.leafCount) {
            context->message(MessageSeverity::Error, "%s: vertex %u has leaf id %u > leafCount %u", owner, v, g.leafIds[v],
                             g.leafCount);
            return Result::InvalidArgument;
        }
        if (g.maskLayers && g.maskLayers[v] != kNoMask && g.maskLayers[v] >= masks.layers) {
            context->message(MessageSeverity::Error, "%s: vertex %u uses mask layer %u but only %u layers were given", owner, v,
                             g.maskLayers[v], masks.layers);
            return Result::InvalidArgument;
        }
        if (g.texcoords && (!std::isfinite(g.texcoords[2 * v]) || !std::isfinite(g.texcoords[2 * v + 1]))) {
            context->message(MessageSeverity::Error, "%s: vertex %u has a non-finite texcoord", owner, v);
            return Result::InvalidArgument;
        }
        for (int k = 0; g.wind && k < 8; ++k) {
            if (!std::isfinite(g.wind[8 * size_t(v) + k])) {
                context->message(MessageSeverity::Error, "%s: vertex %u has a non-finite wind value (GeometryDesc::wind)", owner, v);
                return Result::InvalidArgument;
            }
        }
    }
    if (g.leafTransparency) {
        for (uint32_t l = 0; l < g.leafCount; ++l) {
            const float a = g.leafTransparency[l];
            if (!std::isfinite(a)) {  // never print "nan"/"inf" to the host
                context->message(MessageSeverity::Error, "%s: leaf %u transparency is not a finite number (must be in [0, 1])", owner,
                                 l + 1);
                return Result::InvalidArgument;
            }
            if (!(a >= 0.f && a <= 1.f)) {
                context->message(MessageSeverity::Error, "%s: leaf %u transparency %g is outside [0, 1]", owner, l + 1, double(a));
                return Result::InvalidArgument;
            }
        }
    }
    plan->keptIndices.reserve(g.indexCount);
    for (uint32_t t = 0; t < g.indexCount; t += 3) {
        bool keep = true;
        for (int k = 0; k < 3; ++k) {
            const uint32_t i = g.indices[t + k];
            if (i >= g.vertexCount) {
                context->message(MessageSeverity::Error, "%s: index %u of triangle %u is %u, beyond vertexCount %u", owner, k,
                                 t / 3, i, g.vertexCount);
                return Result::InvalidArgument;
            }
            if (foliageOnly && (!g.leafIds || g.leafIds[i] == 0)) keep = false;
        }
        if (keep) plan->keptIndices.insert(plan->keptIndices.end(), g.indices + t, g.indices + t + 3);
    }
    if (plan->keptIndices.empty()) {
        context->message(MessageSeverity::Error, "%s: geometry has no %s triangles", owner, foliageOnly ? "foliage" : "");
        return Result::InvalidArgument;
    }
    Result r = planMasks(context, masks, owner, plan);
    if (r != Result::Success) return r;
    plan->vertexBytes = VkDeviceSize(g.vertexCount) * (sizeof(PackedVertex) + (g.wind ? sizeof(layout::WindVertex) : 0));
    plan->indexBytes = VkDeviceSize(plan->keptIndices.size()) * sizeof(uint32_t);
    return Result::Success;
}

constexpr VkBufferUsageFlags kVertexUsage = VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
constexpr VkBufferUsageFlags kIndexUsage = VK_BUFFER_USAGE_INDEX_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
constexpr VkImageUsageFlags kMaskUsage = VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT;

// Memory entry names per owner (MemoryReport keeps the pointers: string literals only).
struct EntryNames {
    const char *vertices, *indices, *masks, *staging;
};
EntryNames entryNames(const char* owner) {
    if (std::strcmp(owner, "foliage_mesh") == 0)
        return {"foliage_mesh.vertices", "foliage_mesh.indices", "foliage_mesh.alpha_masks", "foliage_mesh.staging"};
    return {"bake.vertices", "bake.indices", "bake.alpha_masks", "bake.staging"};
}

void addPlanEntries(const Context* context, const Plan& plan, const char* owner, MemoryReport* report) {
    const EntryNames names = entryNames(owner);
    if (plan.vertexBytes > 0) addMemoryEntry(report, names.vertices, bufferMemorySize(context, plan.vertexBytes, kVertexUsage), false);
    if (plan.indexBytes > 0) addMemoryEntry(report, names.indices, bufferMemorySize(context, plan.indexBytes, kIndexUsage), false);
    addMemoryEntry(report, names.masks, imageMemorySize(context, VK_FORMAT_R8_UNORM, plan.maskExtent, plan.maskLayers, kMaskUsage),
                   false);
    addMemoryEntry(report, names.staging,
                   bufferMemorySize(context, plan.vertexBytes + plan.indexBytes + plan.maskBytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT),
                   true);
}

}  // namespace

Result queryGeometryMemory(const Context* context, const GeometryDesc& geometry, const AlphaMaskDesc& masks,
                           bool foliageOnly, const char* owner, MemoryReport* report) noexcept {
    try {
        Plan plan;
        Result r = validateAndPlan(context, geometry, masks, foliageOnly, owner, &plan);
        if (r != Result::Success) return r;
        addPlanEntries(context, plan, owner, report);
        return Result::Success;
    } catch (const std::bad_alloc&) {
        return Result::OutOfHostMemory;
    }
}

Result queryMaskMemory(const Context* context, const AlphaMaskDesc& masks, const char* owner, MemoryReport* report) noexcept {
    Plan plan;
    Result r = planMasks(context, masks, owner, &plan);
    if (r != Result::Success) return r;
    addPlanEntries(context, plan, owner, report);
    return Result::Success;
}

namespace {

// Creates what `plan` needs (vertex and index buffers only when it has geometry), the mask array
// view and sampler. On failure destroys what it made.
Result allocateBuffers(const Context* context, const Plan& plan, GeometryBuffers* out) {
    const VkDeviceSize stagingBytes = plan.vertexBytes + plan.indexBytes + plan.maskBytes;
    Result r = Result::Success;
    if (plan.vertexBytes > 0)
        r = createBuffer(context, plan.vertexBytes, kVertexUsage, MemoryKind::DeviceLocal, "geometry vertices", &out->vertices);
    if (r == Result::Success && plan.indexBytes > 0)
        r = createBuffer(context, plan.indexBytes, kIndexUsage, MemoryKind::DeviceLocal, "geometry indices", &out->indices);
    if (r == Result::Success)
        r = createBuffer(context, stagingBytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, MemoryKind::HostUpload, "geometry staging",
                         &out->staging);
    if (r == Result::Success)
        r = createImage(context, VK_FORMAT_R8_UNORM, plan.maskExtent, plan.maskLayers, kMaskUsage, VK_IMAGE_ASPECT_COLOR_BIT,
                        "alpha masks", &out->masks);
    if (r == Result::Success && plan.maskLayers == 1) {
        // Masks are always sampled through an array view so one shader serves 1 or many layers.
        context->vk.vkDestroyImageView(context->device(), out->masks.view, context->allocator());
        out->masks.view = VK_NULL_HANDLE;
        VkImageViewCreateInfo view{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
        view.image = out->masks.image;
        view.viewType = VK_IMAGE_VIEW_TYPE_2D_ARRAY;
        view.format = VK_FORMAT_R8_UNORM;
        view.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
        const VkResult vr = context->vk.vkCreateImageView(context->device(), &view, context->allocator(), &out->masks.view);
        if (vr != VK_SUCCESS) {
            out->masks.view = VK_NULL_HANDLE;
            r = vulkanFailure(context, vr, "alpha mask view");
        }
    }
    if (r == Result::Success) {
        VkSamplerCreateInfo info{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
        info.magFilter = VK_FILTER_LINEAR;
        info.minFilter = VK_FILTER_LINEAR;
        info.mipmapMode = VK_SAMPLER_MIPMAP_MODE_NEAREST;
        info.addressModeU = info.addressModeV = info.addressModeW = VK_SAMPLER_ADDRESS_MODE_REPEAT;
        info.maxLod = 0.f;
        const VkResult vr = context->vk.vkCreateSampler(context->device(), &info, context->allocator(), &out->maskSampler);
        if (vr != VK_SUCCESS) {
            out->maskSampler = VK_NULL_HANDLE;
            r = vulkanFailure(context, vr, "alpha mask sampler");
        }
    }
    if (r != Result::Success) destroyGeometryBuffers(context, out);
    return r;
}

// The mask layers after the geometry in staging (one opaque texel without masks).
void writeMasks(const Plan& plan, const AlphaMaskDesc& masks, GeometryBuffers* out) {
    auto* bytes = static_cast<uint8_t*>(out->staging.mapped);
    if (plan.hasMasks)
        std::memcpy(bytes + plan.vertexBytes + plan.indexBytes, masks.alpha, plan.maskBytes);
    else
        bytes[plan.vertexBytes + plan.indexBytes] = 255;
    out->maskStagingOffset = plan.vertexBytes + plan.indexBytes;
    out->hasMasks = plan.hasMasks;
}

// The wind records after the packed vertices, and the largest displacement per unit strength.
void writeWind(const GeometryDesc& g, const Plan& plan, GeometryBuffers* out) {
    out->hasWind = true;
    out->windOffset = VkDeviceSize(g.vertexCount) * sizeof(PackedVertex);
    std::memcpy(static_cast<uint8_t*>(out->staging.mapped) + out->windOffset, g.wind,
                size_t(g.vertexCount) * sizeof(layout::WindVertex));
    float reach = 0.f;
    for (uint32_t i : plan.keptIndices) {
        const float* w = g.wind + 8 * size_t(i);
        const glm::vec3 p(g.positions[3 * i], g.positions[3 * i + 1], g.positions[3 * i + 2]);
        reach = std::fmax(reach, wind::displacementBound(p, glm::vec4(w[0], w[1], w[2], w[3]), glm::vec4(w[4], w[5], w[6], w[7]), 1.f));
    }
    out->windReach = reach;
}

}  // namespace

Result createGeometryBuffers(const Context* context, const GeometryDesc& g, const AlphaMaskDesc& masks, bool foliageOnly,
                             const char* owner, GeometryBuffers* out) noexcept {
    *out = {};
    try {
        Plan plan;
        Result r = validateAndPlan(context, g, masks, foliageOnly, owner, &plan);
        if (r != Result::Success) return r;
        r = allocateBuffers(context, plan, out);
        if (r != Result::Success) return r;

        auto* packed = static_cast<PackedVertex*>(out->staging.mapped);
        float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
        for (uint32_t v = 0; v < g.vertexCount; ++v) {
            PackedVertex pv{};
            std::memcpy(pv.position, g.positions + 3 * v, sizeof pv.position);
            if (g.texcoords) std::memcpy(pv.texcoord, g.texcoords + 2 * v, sizeof pv.texcoord);
            pv.leafId = g.leafIds ? g.leafIds[v] : 0u;
            pv.maskLayer = (plan.hasMasks && g.maskLayers) ? g.maskLayers[v] : layout::kMaskNone;
            const float transparency = (pv.leafId > 0 && g.leafTransparency) ? g.leafTransparency[pv.leafId - 1] : 0.f;
            pv.opacity = 1.f - transparency;
            std::memcpy(packed + v, &pv, sizeof pv);
        }
        for (uint32_t i : plan.keptIndices) {
            for (int k = 0; k < 3; ++k) {
                lo[k] = std::fmin(lo[k], g.positions[3 * i + k]);
                hi[k] = std::fmax(hi[k], g.positions[3 * i + k]);
            }
        }
        if (g.wind) writeWind(g, plan, out);
        auto* bytes = static_cast<uint8_t*>(out->staging.mapped);
        std::memcpy(bytes + plan.vertexBytes, plan.keptIndices.data(), plan.indexBytes);
        writeMasks(plan, masks, out);
        out->indexCount = uint32_t(plan.keptIndices.size());
        out->vertexCount = g.vertexCount;
        std::memcpy(out->boundsMin, lo, sizeof lo);
        std::memcpy(out->boundsMax, hi, sizeof hi);
        return Result::Success;
    } catch (const std::bad_alloc&) {
        destroyGeometryBuffers(context, out);
        context->message(MessageSeverity::Error, "%s: out of host memory packing geometry", owner);
        return Result::OutOfHostMemory;
    }
}

Result createMaskBuffers(const Context* context, const AlphaMaskDesc& masks, const char* owner, GeometryBuffers* out) noexcept {
    *out = {};
    Plan plan;
    Result r = planMasks(context, masks, owner, &plan);
    if (r == Result::Success) r = allocateBuffers(context, plan, out);
    if (r == Result::Success) writeMasks(plan, masks, out);
    return r;
}

void recordGeometryUpload(const Context* context, VkCommandBuffer cmd, GeometryBuffers* b) noexcept {
    if (b->uploaded) return;
    const VkBufferCopy vertexCopy{0, 0, b->vertices.size};
    const VkBufferCopy indexCopy{b->vertices.size, 0, b->indices.size};
    if (b->vertices.buffer) context->vk.vkCmdCopyBuffer(cmd, b->staging.buffer, b->vertices.buffer, 1, &vertexCopy);
    if (b->indices.buffer) context->vk.vkCmdCopyBuffer(cmd, b->staging.buffer, b->indices.buffer, 1, &indexCopy);
    imageBarrier(context, cmd, b->masks.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                 VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_PIPELINE_STAGE_2_NONE, VK_ACCESS_2_NONE,
                 VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT);
    VkBufferImageCopy region{};
    region.bufferOffset = b->maskStagingOffset;
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, b->masks.layers};
    region.imageExtent = {b->masks.extent.width, b->masks.extent.height, 1};
    context->vk.vkCmdCopyBufferToImage(cmd, b->staging.buffer, b->masks.image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1,
                                       &region);
    imageBarrier(context, cmd, b->masks.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                 VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                 VK_PIPELINE_STAGE_2_FRAGMENT_SHADER_BIT, VK_ACCESS_2_SHADER_SAMPLED_READ_BIT);
    b->masks.layout = VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL;
    memoryBarrier(context, cmd, VK_PIPELINE_STAGE_2_COPY_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT,
                  VK_PIPELINE_STAGE_2_VERTEX_ATTRIBUTE_INPUT_BIT | VK_PIPELINE_STAGE_2_INDEX_INPUT_BIT,
                  VK_ACCESS_2_VERTEX_ATTRIBUTE_READ_BIT | VK_ACCESS_2_INDEX_READ_BIT);
    b->uploaded = true;
}

void destroyGeometryBuffers(const Context* context, GeometryBuffers* b) noexcept {
    destroyBuffer(context, &b->vertices);
    destroyBuffer(context, &b->indices);
    destroyBuffer(context, &b->staging);
    destroyImage(context, &b->masks);
    if (b->maskSampler) context->vk.vkDestroySampler(context->device(), b->maskSampler, context->allocator());
    *b = {};
}

}  // namespace canopy
